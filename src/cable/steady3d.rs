//! Steady state of the 3-D chain at constant tow velocity: the exact equilibrium of the
//! discretised chain (the settled dynamics), and beside it the classical continuous cable
//! equations of [`super::steady`].
//!
//! # The discrete equilibrium
//! At constant velocity every point of a settled chain moves with the tow point, so each link
//! sees the same relative water velocity `v_r` (tow velocity minus current) and carries the
//! uniform load `f = f_drag(e, v_r) + w z` per length (no rotation, no inertia force). The
//! chain lies in the vertical plane of `v_r`. With `S_{k+1} = sum_{j>k} F_j` the load of
//! the links below link k (`F_j = l_j f_j`), the hinge force on link k from link k+1 is
//! `S_{k+1}` and the moment balance of link k about its hinge is
//!
//! ```text
//! e_k x (F_k(e_k) / 2 + S_{k+1}) = 0,
//! ```
//!
//! one equation in the pitch `phi_k` of link k (`e = cos phi h + sin phi z`, `h` aft): solved
//! from the tail up by bisection on the normal component `n(phi) . (F/2 + S)`, which goes
//! from positive at `phi = -90 deg` to negative at `+90 deg`. The tail link sits exactly at
//! its section's critical angle (`S = 0`: `w cos phi = 1/2 rho Cdn D U^2 sin^2 phi` for
//! Morison drag), and every link of a uniform section below which the chain is at that
//! section's critical angle stays there: the discrete chain reproduces the continuous
//! cable's critical angle exactly. The tension at the top hinge of link k is `|S_k|`; the
//! tow tension `|S_1|`.

use nalgebra::Vector3;

use super::chain3d::{ArrayPose3, Chain3Model};
use super::sim3d::CHART_POLE_COS;
use super::steady::{SteadyState, steady_state};
use crate::error::{Error, Result};
use crate::ship::ShipState;

/// The settled chain at constant tow velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium3 {
    /// Chart coordinates `[psi; phi]` of the links (length 2N, zero rates): yaw going aft in
    /// mathematical radians (counter-clockwise from east), pitch below the horizontal in
    /// radians.
    pub q: Vec<f64>,
    /// Node positions `p_0` (tow point) .. `p_N` (z depth below the surface), m.
    pub nodes: Vec<Vector3<f64>>,
    /// Pitch of every link below the horizontal, radians (positive: descending aft).
    pub pitch: Vec<f64>,
    /// Tension at the top hinge of every link, N (the first is the tow tension).
    pub tension: Vec<f64>,
    /// Tow tension, N.
    pub tow_tension_n: f64,
    /// The array pose.
    pub pose: ArrayPose3,
}

/// The equilibrium of `model` behind a ship moving steadily with `ship`'s velocity (its
/// acceleration is ignored), the tow point at the ship's position and the tow depth.
///
/// Without relative water speed a heavy chain hangs vertically (a neutrally buoyant one
/// trails horizontally along the reverse of the ship's course); errors: a link at its
/// chart's pole (e.g. a hanging chain in the default chart), or a load that pushes the chain
/// forward (no tensioned root).
pub fn equilibrium(model: &Chain3Model, ship: &ShipState) -> Result<Equilibrium3> {
    let (tow, vel, _) = model.tow_point(ship);
    let vr = vel - model.current();
    let speed = vr.norm();
    let h = if speed > 0.0 {
        -vr / speed
    } else {
        let b = ship.course_math() + std::f64::consts::PI;
        Vector3::new(b.cos(), b.sin(), 0.0)
    };
    let z = Vector3::z();
    let n = model.len();
    let links = model.planar().links();
    let w = model.submerged_weights();
    let mut pitch = vec![0.0; n];
    let mut tension = vec![0.0; n];
    let mut s_below = Vector3::zeros();
    let load = |k: usize, e: &Vector3<f64>| -> Vector3<f64> {
        (model.drag_force(k, e, &vr) + z * w[k]) * links[k].length
    };
    for k in (0..n).rev() {
        let dir = |phi: f64| h * phi.cos() + z * phi.sin();
        let normal = |phi: f64| -h * phi.sin() + z * phi.cos();
        let g = |phi: f64| normal(phi).dot(&(load(k, &dir(phi)) * 0.5 + s_below));
        let (mut lo, mut hi) = (-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        let (glo, ghi) = (g(lo), g(hi));
        let phi = if glo == 0.0 && ghi == 0.0 {
            // No flow: the load is vertical and the link hangs along it (straight down for
            // a heavy chain, up for a buoyant one), or trails horizontally without load.
            let vz = (load(k, &h) * 0.5 + s_below).z;
            if vz > 0.0 {
                std::f64::consts::FRAC_PI_2
            } else if vz < 0.0 {
                -std::f64::consts::FRAC_PI_2
            } else {
                0.0
            }
        } else if glo < 0.0 || ghi > 0.0 {
            return Err(Error::Solver {
                message: format!(
                    "steady state: link {} has no tensioned equilibrium (the load below it \
                     pushes it towards the tow point)",
                    k + 1
                ),
            });
        } else {
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if g(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
                if hi - lo < 1e-15 {
                    break;
                }
            }
            0.5 * (lo + hi)
        };
        pitch[k] = phi;
        s_below += load(k, &dir(phi));
        tension[k] = s_below.norm();
    }
    let mut q = vec![0.0; 2 * n];
    for k in 0..n {
        let e = h * pitch[k].cos() + z * pitch[k].sin();
        let (psi, phi) = model.chart().coordinates(&e);
        if phi.cos().abs() < CHART_POLE_COS {
            return Err(Error::Solver {
                message: format!(
                    "steady state: link {} lies at its chart's pole (pitch {:.3} deg); use a \
                     chart whose pole is far from the chain's attitudes",
                    k + 1,
                    pitch[k].to_degrees()
                ),
            });
        }
        q[k] = psi;
        q[n + k] = phi;
    }
    let nodes = model.nodes(tow, &q);
    let pose = model.array_pose(&nodes);
    Ok(Equilibrium3 {
        q,
        nodes,
        tow_tension_n: tension[0],
        pitch,
        tension,
        pose,
    })
}

/// The steady state two ways, for a tow at `speed_mps` through still water: the settled
/// discrete chain and the classical continuous cable equations.
#[derive(Debug, Clone, PartialEq)]
pub struct Steady3 {
    /// Tow speed through the water, m/s.
    pub speed_mps: f64,
    /// The discrete chain's equilibrium (tow point at the origin at the tow depth, towed
    /// towards +x).
    pub chain: Equilibrium3,
    /// The classical cable equations (depths below the tow point, Morison forms).
    pub classical: SteadyState,
    /// Critical angle of every section, degrees below the horizontal.
    pub critical_deg: Vec<f64>,
    /// Depth below the surface of the array head, CG and tail: chain, classical (m).
    pub array_depth_m: [[f64; 3]; 2],
    /// Horizontal layback of the array head, CG and tail behind the tow point: chain,
    /// classical (m).
    pub array_layback_m: [[f64; 3]; 2],
    /// Pitch of the array chord, degrees, positive head up: chain, classical.
    pub array_pitch_deg: [f64; 2],
    /// Tow tension, N: chain, classical.
    pub tow_tension_n: [f64; 2],
}

/// Both steady states of `model` at `speed_mps` (see [`Steady3`]).
pub fn steady3(model: &Chain3Model, speed_mps: f64) -> Result<Steady3> {
    if !(speed_mps.is_finite() && speed_mps > 0.0) {
        return Err(Error::invalid(
            "steady state",
            "speed",
            format!("must be finite and > 0 m/s (got {speed_mps})"),
        ));
    }
    // Still water: the equilibrium depends on the speed through the water only.
    let still = Chain3Model::new(
        super::chain::ChainModel::new(
            model.planar().sections().to_vec(),
            model.planar().drag_law(),
            model.planar().quadrature_points(),
            model.planar().rho(),
            nalgebra::Vector2::zeros(),
        ),
        model.gravity(),
        model.tow_depth(),
    )?
    .with_chart(*model.chart());
    let ship = ShipState {
        t: 0.0,
        pos: nalgebra::Vector2::zeros(),
        vel: nalgebra::Vector2::new(speed_mps, 0.0),
        acc: nalgebra::Vector2::zeros(),
    };
    let chain = equilibrium(&still, &ship)?;
    let classical = steady_state(model.planar(), speed_mps, model.gravity())?;
    let p = &chain.pose;
    let d0 = model.tow_depth();
    let cd = classical.array_depth_m;
    let cl = classical.array_layback_m;
    let classical_pitch = (cd[2] - cd[0]).atan2(cl[2] - cl[0]).to_degrees();
    Ok(Steady3 {
        speed_mps,
        critical_deg: classical.critical_deg.clone(),
        array_depth_m: [
            [p.head.z, p.cg.z, p.tail.z],
            [d0 + cd[0], d0 + cd[1], d0 + cd[2]],
        ],
        array_layback_m: [[-p.head.x, -p.cg.x, -p.tail.x], cl],
        array_pitch_deg: [p.pitch.to_degrees(), classical_pitch],
        tow_tension_n: [chain.tow_tension_n, classical.tow_tension_n],
        chain,
        classical,
    })
}
