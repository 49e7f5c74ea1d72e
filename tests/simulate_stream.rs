//! `simulate`'s streaming path (issue 16): the rows handed on one at a time by
//! [`CableModel::stream`] over the lazy output times are the collected track's bit for bit,
//! planar, in 3-D and for the wake-following model, and the CSV built from them row by row
//! is the collected CSV byte for byte.

use towed_tma::cable::{self, ArrayTrack3, TowModel, TrackPoint3};
use towed_tma::report;
use towed_tma::scenario::Scenario;

/// Every number of a point, as bits.
fn bits(p: &TrackPoint3) -> Vec<u64> {
    let mut v = vec![
        p.ship.t,
        p.ship.pos.x,
        p.ship.pos.y,
        p.pose.cg.x,
        p.pose.cg.y,
        p.pose.cg.z,
        p.pose.head.x,
        p.pose.tail.z,
        p.pose.heading,
        p.pose.pitch,
        p.tow_tension_n,
    ];
    v.extend(p.nodes.iter().flat_map(|n| [n.x, n.y, n.z]));
    v.into_iter().map(f64::to_bits).collect()
}

/// The collected track's point `i`.
fn point(track: &ArrayTrack3, i: usize) -> TrackPoint3 {
    TrackPoint3 {
        ship: track.ship[i],
        nodes: track.nodes[i].clone(),
        pose: track.poses[i],
        tow_tension_n: track.tow_tension_n[i],
    }
}

/// The CSV from streamed points, row by row (as `simulate` writes it).
fn csv_of(points: &[TrackPoint3], nodes: bool) -> String {
    let nn = points.first().map_or(0, |p| p.nodes.len());
    let mut out = report::simulate_header(if nodes { nn } else { 0 });
    for p in points {
        let ns: &[_] = if nodes { &p.nodes } else { &[] };
        report::simulate_row(&mut out, p.ship.t, &p.ship, &p.pose, p.tow_tension_n, ns);
    }
    out
}

#[test]
fn streamed_rows_are_the_collected_track_bit_for_bit() {
    for dims in [2u8, 3] {
        let mut sc = Scenario::paper();
        sc.cable.dimensions = dims;
        sc.simulation.every_s = 120.0;
        sc.simulation.duration_s = 1500.0;
        sc.validate().unwrap();
        let model = sc.cable_model().unwrap();
        let ship = sc.trajectory().unwrap();
        let settings = sc.integrator_settings();
        let times: Vec<f64> = sc.output_times().collect();
        assert_eq!(times.last(), Some(&1500.0), "the last time is the duration");
        let track = model.track(ship.as_ref(), &times, &settings).unwrap();
        let mut points = Vec::new();
        let stats = model
            .stream(ship.as_ref(), sc.output_times(), &settings, |p| {
                points.push(p);
                Ok(())
            })
            .unwrap();
        assert_eq!(stats, track.stats, "dimensions {dims}");
        assert_eq!(points.len(), times.len());
        for (i, p) in points.iter().enumerate() {
            assert_eq!(
                bits(p),
                bits(&point(&track, i)),
                "dimensions {dims}, row {i}"
            );
        }
        for nodes in [false, true] {
            assert_eq!(csv_of(&points, nodes), report::simulate_csv(&track, nodes));
        }

        // The wake-following model, point by point.
        let planar = model.planar();
        let w =
            cable::array_track(planar, ship.as_ref(), &times, TowModel::Wake, &settings).unwrap();
        let w = ArrayTrack3::from_planar(&w, &vec![0.0; times.len()]);
        for (i, &t) in times.iter().enumerate() {
            let p = cable::wake_point(planar, ship.as_ref(), t);
            assert_eq!(bits(&p), bits(&point(&w, i)), "wake row {i}");
        }
    }
}

/// An error from the sink ends the run at once with that error.
#[test]
fn a_failing_sink_ends_the_run() {
    let sc = Scenario::paper();
    let model = sc.cable_model().unwrap();
    let ship = sc.trajectory().unwrap();
    let mut rows = 0;
    let e = model
        .stream(
            ship.as_ref(),
            sc.output_times(),
            &sc.integrator_settings(),
            |_| {
                rows += 1;
                if rows == 3 {
                    Err(towed_tma::Error::invalid("test", "sink", "full"))
                } else {
                    Ok(())
                }
            },
        )
        .unwrap_err();
    assert_eq!(rows, 3);
    assert!(e.to_string().contains("full"), "{e}");
}
