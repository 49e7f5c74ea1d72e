//! The 3-D steady-state table of `towed-tma steady`: the settled chain and the classical
//! cable equations side by side.

use std::fmt::Write as _;

use crate::cable::steady3d::Steady3;
use crate::cable::{Chain3Model, DragLaw};
use crate::units;

/// The table of [`crate::cable::steady3`]: per section the critical angle; along the cable
/// (every few links) tension, pitch and depth of the settled discrete chain beside the
/// classical cable equations' at the same arc length; then the tow tension, the array's
/// depths, layback and pitch, both ways.
pub fn steady3_table(model: &Chain3Model, st: &Steady3) -> String {
    let planar = model.planar();
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Steady state in 3-D at {:.3} kn ({:.4} m/s) through the water: water density {} \
         kg/m^3, gravity {} m/s^2, tow point {} m deep, {} drag, {} links",
        units::mps_to_knots(st.speed_mps),
        st.speed_mps,
        planar.rho(),
        model.gravity(),
        model.tow_depth(),
        planar.drag_law().name(),
        planar.len()
    );
    let _ = writeln!(
        o,
        "chain: the settled dynamics (the exact equilibrium of the discretised chain); \
         classical: the continuous cable equations integrated from the tail (Morison forms{})",
        if planar.drag_law() == DragLaw::Morison {
            ""
        } else {
            "; the chain runs the paper's law"
        }
    );
    let _ = writeln!(
        o,
        "\nSections (critical angle: w cos phi_c = 1/2 rho Cdn D U^2 sin^2 phi_c, \
         w = (mu - rho pi D^2/4) g):"
    );
    for ((s, c), w) in planar
        .sections()
        .iter()
        .zip(&st.critical_deg)
        .zip(section_weights(model))
    {
        let _ = writeln!(
            o,
            "  {:<12} {:8.1} m  w {:7.3} N/m  critical angle {:7.3} deg below horizontal",
            s.name, s.length, w, c
        );
    }
    let _ = writeln!(
        o,
        "\n{:>9} | {:>11} {:>9} {:>9} | {:>11} {:>9} {:>9}  section",
        "s_m", "chain_T_N", "pitch_deg", "depth_m", "classic_T_N", "pitch_deg", "depth_m"
    );
    let links = planar.links();
    let n = links.len();
    let step = (n / 20).max(1);
    let mut s_top = 0.0;
    let classical = &st.classical.points;
    for k in 0..n {
        let last = k + 1 == n;
        let boundary = k == 0 || links[k].section != links[k - 1].section;
        if k % step == 0 || last || boundary {
            // The chain's tension at the top hinge of link k, its pitch, the depth there.
            let c = classical
                .iter()
                .min_by(|a, b| {
                    (a.s_from_tow_m - s_top)
                        .abs()
                        .total_cmp(&(b.s_from_tow_m - s_top).abs())
                })
                .expect("the classical solution has points");
            let _ = writeln!(
                o,
                "{:9.1} | {:11.1} {:9.3} {:9.2} | {:11.1} {:9.3} {:9.2}  {}",
                s_top,
                st.chain.tension[k],
                st.chain.pitch[k].to_degrees(),
                st.chain.nodes[k].z,
                c.tension_n,
                c.pitch_deg,
                model.tow_depth() + c.depth_m,
                planar.sections()[links[k].section].name
            );
        }
        s_top += links[k].length;
    }
    let _ = writeln!(o, "\n{:<22} {:>12} {:>12}", "", "chain", "classical");
    let _ = writeln!(
        o,
        "{:<22} {:>12.1} {:>12.1}",
        "tow tension, N", st.tow_tension_n[0], st.tow_tension_n[1]
    );
    for (what, both) in [
        ("depth", &st.array_depth_m),
        ("layback", &st.array_layback_m),
    ] {
        for (i, name) in ["head", "CG", "tail"].iter().enumerate() {
            let _ = writeln!(
                o,
                "{:<22} {:>12.2} {:>12.2}",
                format!("array {name} {what}, m"),
                both[0][i],
                both[1][i]
            );
        }
    }
    let _ = writeln!(
        o,
        "{:<22} {:>12.3} {:>12.3}",
        "array pitch, deg", st.array_pitch_deg[0], st.array_pitch_deg[1]
    );
    let _ = writeln!(
        o,
        "(depths below the surface; layback horizontal behind the tow point; pitch of the \
         array chord from the horizontal, positive head up)"
    );
    o
}

/// Submerged weight per length of each section, N/m (that of its first link).
fn section_weights(model: &Chain3Model) -> Vec<f64> {
    let links = model.planar().links();
    let w = model.submerged_weights();
    (0..model.planar().sections().len())
        .map(|s| {
            links
                .iter()
                .position(|l| l.section == s)
                .map_or(0.0, |k| w[k])
        })
        .collect()
}
