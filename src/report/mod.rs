//! Human- and machine-facing output: CSV writers and text tables. Formatting lives here;
//! the numbers come from the library's modules.

pub mod plot;
mod steady3;

pub use steady3::steady3_table;

use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::cable::steady::SteadyState;
use crate::cable::{ArrayPose3, ArrayTrack3, ChainModel};
use crate::csvio::fmt_f64;
use crate::ship::ShipState;
use crate::units;

/// The contract columns of `simulate`'s CSV, in order.
pub const SIMULATE_COLUMNS: [&str; 16] = [
    "t_s",
    "ship_x_m",
    "ship_y_m",
    "ship_course_deg",
    "array_cg_x_m",
    "array_cg_y_m",
    "array_heading_deg",
    "array_head_x_m",
    "array_head_y_m",
    "array_tail_x_m",
    "array_tail_y_m",
    "array_cg_z_m",
    "array_head_z_m",
    "array_tail_z_m",
    "tow_tension_n",
    "array_pitch_deg",
];

/// Renders an [`ArrayTrack3`] as `simulate`'s CSV: the contract columns (x east, y north,
/// metres, the horizontal projection; course and heading nautical degrees in [0, 360), the
/// array heading that of the horizontal projection of the chord from tail to head; z depth
/// below the surface, positive down, m; tow tension, N; pitch of the array chord from the
/// horizontal, degrees, positive head up), then with `nodes` every node's position
/// `node_K_x_m,node_K_y_m,node_K_z_m` (K = 0 is the tow point). A planar track has z = 0
/// and pitch 0.
pub fn simulate_csv(track: &ArrayTrack3, nodes: bool) -> String {
    let nn = track.nodes.first().map_or(0, Vec::len);
    let mut out = simulate_header(if nodes { nn } else { 0 });
    for (i, &t) in track.times.iter().enumerate() {
        simulate_row(
            &mut out,
            t,
            &track.ship[i],
            &track.poses[i],
            track.tow_tension_n[i],
            if nodes { &track.nodes[i] } else { &[] },
        );
    }
    out
}

/// The header line of [`simulate_csv`] with the columns of `nodes` nodes (0: none).
pub fn simulate_header(nodes: usize) -> String {
    let mut out = SIMULATE_COLUMNS.join(",");
    for k in 0..nodes {
        let _ = write!(out, ",node_{k}_x_m,node_{k}_y_m,node_{k}_z_m");
    }
    out.push('\n');
    out
}

/// One row of [`simulate_csv`] appended to `out`: time `t`, the ship, the array pose, the
/// tow tension and the positions of `nodes` (empty: no node columns). What `simulate`
/// writes as the cable model reaches each time ([`crate::cable::CableModel::stream`]).
pub fn simulate_row(
    out: &mut String,
    t: f64,
    s: &ShipState,
    p: &ArrayPose3,
    tow_tension_n: f64,
    nodes: &[Vector3<f64>],
) {
    let vals = [
        t,
        s.pos.x,
        s.pos.y,
        s.course_deg(),
        p.cg.x,
        p.cg.y,
        units::math_rad_to_nautical_deg(p.heading),
        p.head.x,
        p.head.y,
        p.tail.x,
        p.tail.y,
        p.cg.z,
        p.head.z,
        p.tail.z,
        tow_tension_n,
        p.pitch.to_degrees(),
    ];
    let row: Vec<String> = vals.iter().map(|v| fmt_f64(round_mm(*v))).collect();
    out.push_str(&row.join(","));
    for n in nodes {
        let _ = write!(
            out,
            ",{},{},{}",
            fmt_f64(round_mm(n.x)),
            fmt_f64(round_mm(n.y)),
            fmt_f64(round_mm(n.z))
        );
    }
    out.push('\n');
}

/// Rounds to 1e-6 (micrometres, micro-degrees): far below any physical accuracy, and it keeps
/// the CSV short and stable across platforms' last-bit differences.
fn round_mm(v: f64) -> f64 {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 { 0.0 } else { r }
}

/// The steady-state table printed by `towed-tma steady`.
pub fn steady_table(model: &ChainModel, st: &SteadyState) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Steady state at {:.3} kn ({:.4} m/s), water density {} kg/m^3, Morison drag",
        units::mps_to_knots(st.speed_mps),
        st.speed_mps,
        model.rho()
    );
    let _ = writeln!(
        o,
        "\nSections (critical angle: w cos phi_c = 1/2 rho Cdn D U^2 sin^2 phi_c):"
    );
    for (s, c) in model.sections().iter().zip(&st.critical_deg) {
        let _ = writeln!(
            o,
            "  {:<12} {:8.1} m  critical angle {:7.3} deg below horizontal",
            s.name, s.length, c
        );
    }
    let _ = writeln!(
        o,
        "\n{:>10} {:>12} {:>10} {:>10} {:>11}  section",
        "s_m", "tension_N", "pitch_deg", "depth_m", "layback_m"
    );
    let n = st.points.len();
    let step = (n / 20).max(1);
    let mut last_sec = usize::MAX;
    for (i, p) in st.points.iter().enumerate() {
        let boundary = p.section != last_sec;
        if i % step == 0 || i == n - 1 || boundary {
            let _ = writeln!(
                o,
                "{:10.1} {:12.1} {:10.3} {:10.2} {:11.2}  {}",
                p.s_from_tow_m,
                p.tension_n,
                p.pitch_deg,
                p.depth_m,
                p.layback_m,
                model.sections()[p.section].name
            );
        }
        last_sec = p.section;
    }
    let _ = writeln!(o, "\nTow-point tension: {:.1} N", st.tow_tension_n);
    let names = ["head", "CG", "tail"];
    for ((name, depth), layback) in names.iter().zip(st.array_depth_m).zip(st.array_layback_m) {
        let _ = writeln!(
            o,
            "Array {name:<4}: depth {depth:8.2} m, horizontal layback {layback:8.2} m",
        );
    }
    let _ = writeln!(
        o,
        "\nThe paper's closed-form angle (F_d = broadside drag): {:.3} deg below horizontal as \
         published (weight + buoyancy), {:.3} deg with buoyancy opposing gravity; the paper \
         quotes 5.64 deg.\nOurs (integrated): {:.3} deg at the tow point, {:.3} deg at the array.",
        st.paper.published_deg,
        st.paper.corrected_deg,
        st.points[0].pitch_deg,
        st.points[st.points.len() - 1].pitch_deg
    );
    o
}

/// An array CG path read back from a CSV (`simulate`'s output or a reference code's).
#[derive(Debug, Clone)]
pub struct ArrayPath {
    /// Times, s.
    pub t: Vec<f64>,
    /// CG positions, m.
    pub cg: Vec<nalgebra::Vector2<f64>>,
    /// Headings, nautical degrees, when the file has them.
    pub heading_deg: Option<Vec<f64>>,
}

/// The result of [`ArrayPath::compare`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathComparison {
    /// Number of common times.
    pub common: usize,
    /// Largest CG distance, m.
    pub max_m: f64,
    /// Where it occurs, s.
    pub max_at_s: f64,
    /// RMS CG distance, m.
    pub rms_m: f64,
    /// Largest difference between the two files' nautical headings, degrees in [0, 180] (when
    /// both files have headings).
    pub max_heading_deg: Option<f64>,
}

impl ArrayPath {
    /// Reads `t_s,array_cg_x_m,array_cg_y_m[,array_heading_deg]`.
    pub fn from_csv_path(path: &std::path::Path) -> crate::Result<Self> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| crate::Error::io(path, &e))?;
        let t = crate::csvio::NumericTable::parse(
            &text,
            &name,
            &["t_s", "array_cg_x_m", "array_cg_y_m"],
            &["array_heading_deg"],
        )?;
        t.check_increasing("t_s")?;
        Ok(ArrayPath {
            t: t.column("t_s").to_vec(),
            cg: (0..t.rows())
                .map(|r| nalgebra::Vector2::new(t.get(r, "array_cg_x_m"), t.get(r, "array_cg_y_m")))
                .collect(),
            heading_deg: t
                .has("array_heading_deg")
                .then(|| t.column("array_heading_deg").to_vec()),
        })
    }

    /// Compares at the common times (equal to 1e-6 s); `None` when there are none.
    pub fn compare(&self, other: &ArrayPath) -> Option<PathComparison> {
        let (mut i, mut j) = (0, 0);
        let (mut n, mut max, mut at, mut sum2) = (0usize, 0.0f64, 0.0, 0.0);
        let mut hmax: Option<f64> = None;
        while i < self.t.len() && j < other.t.len() {
            let (a, b) = (self.t[i], other.t[j]);
            if (a - b).abs() <= 1e-6 {
                let d = (self.cg[i] - other.cg[j]).norm();
                if d > max || n == 0 {
                    max = d;
                    at = a;
                }
                sum2 += d * d;
                n += 1;
                if let (Some(ha), Some(hb)) = (&self.heading_deg, &other.heading_deg) {
                    let dh = units::wrap_deg_180(ha[i] - hb[j]).abs();
                    hmax = Some(hmax.map_or(dh, |h| h.max(dh)));
                }
                i += 1;
                j += 1;
            } else if a < b {
                i += 1;
            } else {
                j += 1;
            }
        }
        (n > 0).then(|| PathComparison {
            common: n,
            max_m: max,
            max_at_s: at,
            rms_m: (sum2 / n as f64).sqrt(),
            max_heading_deg: hmax,
        })
    }
}
