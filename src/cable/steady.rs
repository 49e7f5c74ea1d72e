//! Steady state of the towed system at constant speed, in the vertical plane.
//!
//! At constant tow speed U (through the water) the cable lies in the vertical plane of the
//! tow. With arc length s measured from the free tail towards the tow point, pitch phi below
//! the horizontal (positive when the cable descends going aft), tension T, submerged weight
//! per length `w = (mu - rho pi D^2/4) g`, normal drag `Dn = 1/2 rho Cdn D U^2 sin phi |sin phi|`
//! and tangential drag `Dt = 1/2 rho pi Cdt D U^2 cos^2 phi` (the Morison forms), the
//! tangential and normal force balances of an element are the classical steady cable
//! equations (Pode 1951; Blevins, *Applied Fluid Dynamics Handbook*, ch. 10):
//!
//! ```text
//! dT/ds   = Dt + w sin phi
//! T dphi/ds = w cos phi - Dn
//! dx/ds = cos phi,  dz/ds = sin phi       (x forward, z up)
//! ```
//!
//! At the free tail T = 0, so the tail takes the angle where the right-hand side of the
//! normal balance vanishes: the **critical angle** `w cos phi_c = 1/2 rho Cdn D U^2 sin^2 phi_c`,
//! at which a uniform section stays (phi' = 0) while its tension grows linearly. Going up a
//! section with a different critical angle, phi relaxes towards that section's phi_c over a
//! length of order T / (dDn/dphi); far from the ends a long uniform cable is straight at
//! phi_c. The equations are integrated from the tail to the tow point with the crate's
//! adaptive integrator, s playing the role of time.
//!
//! The seed paper's single-angle estimate (its eq. for tan psi_1, psi from the vertical) is
//! `tan psi_1 = (F_d1 + F_d2) / (m_1 g + m_2 g + F_b1 + F_b2)`; buoyancy must oppose
//! gravity, so the corrected form has `m g - F_b` (the submerged weight) in the denominator.
//! The paper does not define F_d; [`PaperAngle`] reports it with F_d the broadside (cross-flow)
//! drag `1/2 rho Cdn D L U^2`, with the published and the corrected sign.

use super::chain::ChainModel;
use super::integrate::{self, Method, OdeSystem};
use crate::error::Result;

/// One point along the steady cable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyPoint {
    /// Arc length from the tow point, m.
    pub s_from_tow_m: f64,
    /// Tension, N.
    pub tension_n: f64,
    /// Pitch below the horizontal, degrees (positive: descending aft).
    pub pitch_deg: f64,
    /// Depth below the tow point, m.
    pub depth_m: f64,
    /// Horizontal distance aft of the tow point, m.
    pub layback_m: f64,
    /// Index of the section this point lies in.
    pub section: usize,
}

/// The seed paper's closed-form angle (see the module docs), from the vertical and from the
/// horizontal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperAngle {
    /// As published (weight plus buoyancy): angle below the horizontal, degrees.
    pub published_deg: f64,
    /// With the buoyancy sign fixed (submerged weight): angle below the horizontal, degrees.
    pub corrected_deg: f64,
}

/// The steady state of the whole system.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// Tow speed through the water, m/s.
    pub speed_mps: f64,
    /// Points from the tow point (first) to the tail (last).
    pub points: Vec<SteadyPoint>,
    /// Critical angle of each section, degrees below the horizontal.
    pub critical_deg: Vec<f64>,
    /// Tension at the tow point, N.
    pub tow_tension_n: f64,
    /// Depth of the array head, CG and tail below the tow point, m.
    pub array_depth_m: [f64; 3],
    /// Horizontal layback of the array head, CG and tail behind the tow point, m.
    pub array_layback_m: [f64; 3],
    /// The paper's closed-form estimate.
    pub paper: PaperAngle,
}

struct Props {
    w: f64,
    kn: f64,
    kt: f64,
}

/// The critical angle (radians below the horizontal) of a section with submerged weight `w`
/// (N/m, negative when buoyant) and normal drag factor `kn U^2` (N/m): the root of
/// `w cos phi - kn U^2 sin phi |sin phi| = 0` in (-pi/2, pi/2), by bisection.
pub fn critical_angle(w: f64, kn_u2: f64) -> f64 {
    if kn_u2 <= 0.0 {
        return std::f64::consts::FRAC_PI_2.copysign(w);
    }
    let g = |phi: f64| w * phi.cos() - kn_u2 * phi.sin() * phi.sin().abs();
    let (mut lo, mut hi) = (-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        // g is decreasing in phi.
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

struct SteadyOde<'a> {
    /// Section properties from the tail up (piece i of the arc-length axis).
    props: &'a [Props],
    u2: f64,
}

impl OdeSystem for SteadyOde<'_> {
    fn dim(&self) -> usize {
        4
    }

    fn rhs(&mut self, _s: f64, piece: usize, y: &[f64], d: &mut [f64]) {
        let p = &self.props[piece.min(self.props.len() - 1)];
        let (t, phi) = (y[0], y[1]);
        let (sn, cs) = phi.sin_cos();
        let dn = p.kn * self.u2 * sn * sn.abs();
        let dt = p.kt * self.u2 * cs * cs;
        d[0] = dt + p.w * sn;
        d[1] = if t > 0.0 { (p.w * cs - dn) / t } else { 0.0 };
        d[2] = cs;
        d[3] = sn;
    }
}

/// Steady state of `model` towed at `speed_mps` through the water under gravity `g`.
pub fn steady_state(model: &ChainModel, speed_mps: f64, g: f64) -> Result<SteadyState> {
    let rho = model.rho();
    let secs = model.sections();
    let props: Vec<Props> = secs
        .iter()
        .map(|s| Props {
            w: (s.mass_per_length - rho * std::f64::consts::PI * s.diameter * s.diameter / 4.0) * g,
            kn: 0.5 * rho * s.cdn * s.diameter,
            kt: 0.5 * rho * std::f64::consts::PI * s.cdt * s.diameter,
        })
        .collect();
    let u2 = speed_mps * speed_mps;
    let critical: Vec<f64> = props
        .iter()
        .map(|p| critical_angle(p.w, p.kn * u2))
        .collect();
    // Integrate from the tail (s = 0) up; sections in reverse order.
    let rev: Vec<usize> = (0..secs.len()).rev().collect();
    let rprops: Vec<Props> = rev
        .iter()
        .map(|&i| Props {
            w: props[i].w,
            kn: props[i].kn,
            kt: props[i].kt,
        })
        .collect();
    let mut bounds = Vec::new();
    let mut acc = 0.0;
    for &i in &rev[..rev.len() - 1] {
        acc += secs[i].length;
        bounds.push(acc);
    }
    let total: f64 = secs.iter().map(|s| s.length).sum();
    // Output every ~ total/2000 m and at the section boundaries.
    let n_out = 2000usize;
    let mut outs: Vec<f64> = (1..=n_out)
        .map(|i| total * i as f64 / n_out as f64)
        .collect();
    outs.extend(bounds.iter().copied());
    outs.sort_by(f64::total_cmp);
    outs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let phi_tail = critical[secs.len() - 1];
    let mut ode = SteadyOde { props: &rprops, u2 };
    // Start just above the tail with the exact uniform-section solution (phi = phi_c,
    // T = (Dt + w sin phi_c) s) to step over the T = 0 singularity.
    let s0 = 1e-6 * total;
    let p = &rprops[0];
    let t0 = (p.kt * u2 * phi_tail.cos().powi(2) + p.w * phi_tail.sin()) * s0;
    let y0 = [
        t0.max(1e-12),
        phi_tail,
        s0 * phi_tail.cos(),
        s0 * phi_tail.sin(),
    ];
    let mut raw: Vec<(f64, [f64; 4])> = vec![(0.0, [0.0, phi_tail, 0.0, 0.0])];
    integrate::integrate(
        &mut ode,
        s0,
        &y0,
        &bounds,
        &outs,
        Method::Adaptive {
            rel_tol: 1e-10,
            abs_tol: 1e-10,
            max_step: total / 200.0,
        },
        |s, y| raw.push((s, [y[0], y[1], y[2], y[3]])),
    )?;
    let (x_top, z_top) = {
        let last = raw.last().expect("points").1;
        (last[2], last[3])
    };
    let section_at = |s_tail: f64| -> usize {
        let k = bounds.partition_point(|&b| b < s_tail - 1e-9);
        rev[k.min(rev.len() - 1)]
    };
    let mut points: Vec<SteadyPoint> = raw
        .iter()
        .map(|(s, y)| SteadyPoint {
            s_from_tow_m: total - s,
            tension_n: y[0],
            pitch_deg: y[1].to_degrees(),
            depth_m: z_top - y[3],
            layback_m: x_top - y[2],
            section: section_at(*s),
        })
        .collect();
    points.reverse();
    let interp = |s_tow: f64| -> (f64, f64) {
        let i = points
            .partition_point(|p| p.s_from_tow_m < s_tow)
            .clamp(1, points.len() - 1);
        let (a, b) = (&points[i - 1], &points[i]);
        let f = (s_tow - a.s_from_tow_m) / (b.s_from_tow_m - a.s_from_tow_m);
        (
            a.depth_m + f * (b.depth_m - a.depth_m),
            a.layback_m + f * (b.layback_m - a.layback_m),
        )
    };
    let head = model.length_to_array_head();
    let cg = model.length_to_array_cg();
    let tail = head + model.array_length();
    let (dh, lh) = interp(head);
    let (dc, lc) = interp(cg);
    let (dt, lt) = interp(tail);

    // The paper's estimate.
    let mut fd = 0.0;
    let mut weight = 0.0;
    let mut buoy = 0.0;
    for s in secs {
        fd += 0.5 * rho * s.cdn * s.diameter * s.length * u2;
        weight += s.mass_per_length * s.length * g;
        buoy += rho * g * std::f64::consts::PI * s.diameter * s.diameter / 4.0 * s.length;
    }
    let from_vertical = |den: f64| (fd / den).atan();
    let paper = PaperAngle {
        published_deg: 90.0 - from_vertical(weight + buoy).to_degrees(),
        corrected_deg: 90.0 - from_vertical(weight - buoy).to_degrees(),
    };
    Ok(SteadyState {
        speed_mps,
        tow_tension_n: points[0].tension_n,
        points,
        critical_deg: critical.iter().map(|c| c.to_degrees()).collect(),
        array_depth_m: [dh, dc, dt],
        array_layback_m: [lh, lc, lt],
        paper,
    })
}
