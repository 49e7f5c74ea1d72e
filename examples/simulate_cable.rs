//! Simulate the towed cable and array behind the seed paper's manoeuvring ship and read the
//! array pose (centre of gravity, heading, depth) every two minutes: the scenario's cable
//! model, in three dimensions (weight, buoyancy, the tow point 5 m deep).
//!
//! `cargo run --release --example simulate_cable`

use towed_tma::scenario::Scenario;
use towed_tma::units;

fn main() -> towed_tma::Result<()> {
    let sc = Scenario::paper();
    let model = sc.cable_model()?;
    let ship = sc.trajectory()?;
    let times: Vec<f64> = (0..=15).map(|k| 120.0 * k as f64).collect();
    let track = model.track(ship.as_ref(), &times, &sc.integrator_settings())?;
    println!(
        "  t (s)   ship course   array CG x, y (m)      array heading   CG behind ship   CG depth"
    );
    for ((t, s), p) in track.times.iter().zip(&track.ship).zip(&track.poses) {
        // Poses are in SI and mathematical angles inside; nautical degrees at the interface.
        println!(
            "{t:7.0} {:9.1} deg   {:8.1} {:8.1}   {:9.1} deg   {:8.1} m   {:6.1} m",
            units::math_rad_to_nautical_deg(s.vel.y.atan2(s.vel.x)),
            p.cg.x,
            p.cg.y,
            units::math_rad_to_nautical_deg(p.heading),
            (p.cg.xy() - s.pos).norm(),
            p.cg.z
        );
    }
    Ok(())
}
