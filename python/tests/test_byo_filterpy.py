"""Bring your own filter: a FilterPy EKF run on the runs `engagement(...).runs(...)` gives,
told the harness's prior, motion model and sensor positions, reproduces our EKF's per-run
errors; and `score` puts it in a study beside ours with the same metrics and paired
comparison.

Both are the same algorithm (predict F P F^T + Q; Joseph-form update with the wrapped
bearing residual, docs/tracking.md, *Filters*) in two implementations, so they agree to
rounding: the tolerance 1e-6 m on errors of tens to thousands of metres allows ~1e-9
relative, where rounding over 30 steps is ~1e-12 relative. A different prior, a missed
angle wrap, a different Q or a sensor off by a sample would each move them by metres."""

import math

import numpy as np
import pytest

import towed_tma as tt

filterpy = pytest.importorskip("filterpy.kalman")

HULL = tt.Scenario.hull_benchmark()
SEED = 20261215
RUNS = range(20)


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def filterpy_ekf(run, sensor, eng):
    """FilterPy's ExtendedKalmanFilter on one run: its means, covariances and NIS."""
    s = run["sensors"][sensor]
    pos, z, t = s["positions"], run["bearings_rad"], run["t_s"]
    kf = filterpy.ExtendedKalmanFilter(dim_x=4, dim_z=1)
    kf.x = s["x0"].copy()
    kf.P = s["P0"].copy()
    kf.R = np.array([[run["bearing_sd_rad"] ** 2]])
    n = len(z)
    X, P, nis = np.empty((n, 4)), np.empty((n, 4, 4)), np.full(n, np.nan)
    X[0], P[0] = kf.x, kf.P

    def hx(x, p):  # mathematical bearing of the target from the sensor p
        return np.array([math.atan2(x[1] - p[1], x[0] - p[0])])

    def jac(x, p):
        dx, dy = x[0] - p[0], x[1] - p[1]
        r2 = dx * dx + dy * dy
        return np.array([[-dy / r2, dx / r2, 0.0, 0.0]])

    for k in range(1, n):
        dt = t[k] - t[k - 1]
        kf.F = eng.transition(dt)
        kf.Q = eng.process_noise(dt)
        kf.predict()
        kf.update(np.array([z[k]]), jac, hx, args=(pos[k],), hx_args=(pos[k],),
                  residual=lambda a, b: np.array([wrap(a[0] - b[0])]))
        X[k], P[k] = kf.x, kf.P
        nis[k] = kf.y[0] ** 2 / kf.S[0, 0]
    return X, P, nis


@pytest.fixture(scope="module")
def tracks():
    eng = tt.engagement(HULL)
    out = []
    for run in eng.runs(SEED, RUNS, sensors=["ship"]):
        X, P, nis = filterpy_ekf(run, "ship", eng)
        out.append((run, X, P, nis))
    return eng, out


def test_runs_are_the_harness_draws(tracks):
    """The yielded truth and bearings are measure()'s, run for run."""
    eng, out = tracks
    for run, *_ in out[:3]:
        m = tt.measure(HULL, SEED, run["run"])
        np.testing.assert_array_equal(run["truth"][:, 0], m["true_x_m"])
        np.testing.assert_array_equal(run["true_sensor"][:, 1], m["true_sensor_y_m"])
        # measure writes nautical degrees; bearings_rad are mathematical radians.
        naut = np.degrees(np.array([wrap(math.pi / 2 - b) for b in run["bearings_rad"]]))
        np.testing.assert_allclose(naut, m["bearing_deg"], rtol=0, atol=1e-12)


def test_filterpy_ekf_reproduces_our_ekf_per_run(tracks):
    eng, out = tracks
    worst = 0.0
    for run, X, P, nis in out:
        ours = eng.evaluate(SEED, run["run"], "ekf", "ship")
        theirs = eng.score_run(SEED, run["run"], X, P, nis)
        for key in ("pos_err_m", "vel_err_mps"):
            d = np.max(np.abs(theirs[key] - ours[key]))
            worst = max(worst, d)
            assert d < 1e-6, (run["run"], key, d)
        np.testing.assert_allclose(theirs["nees"], ours["nees"], rtol=1e-6)
        np.testing.assert_allclose(theirs["nis"][1:], ours["nis"][1:], rtol=1e-6)
        assert theirs["lost"] == ours["lost"]
    print(f"largest per-sample error difference over {len(out)} runs: {worst:.3e} m")


def test_score_sets_the_user_row_beside_ours(tracks):
    eng, out = tracks
    st = tt.score({"ship": [(X, P, nis) for _, X, P, nis in out]}, HULL, name="filterpy-ekf",
                  seed=SEED, runs=RUNS, filters=["ekf"])
    s = st.summary
    assert list(s["filter"]) == ["ekf", "filterpy-ekf"]
    assert list(s["runs_lost"]) == [s["runs_lost"][0]] * 2
    for col in ("final_rmse_pos_m", "mean_rmse_pos_m", "anees"):
        np.testing.assert_allclose(s[col][1], s[col][0], rtol=1e-9, err_msg=col)
    # The built-in row is exactly mc's on the same runs.
    ref = tt.mc(HULL, runs=20, seed=SEED, filters=["ekf"], sensors=["ship"]).summary
    for col in ref:
        a, b = np.asarray(ref[col])[0], np.asarray(s[col])[0]
        assert a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b)), col
    # The paired comparison of the two rows, as mc prints it.
    assert "ship: filterpy-ekf vs ekf: mean(e(filterpy-ekf)^2 - e(ekf)^2)" in st.table


def test_a_failed_run_counts_as_lost_and_failed(tracks):
    eng, out = tracks
    entries = [(X, P) for _, X, P, _ in out]
    entries[4] = None
    with pytest.warns(UserWarning, match="19 run\\(s\\) of 'mine' have no nis"):
        s = tt.score({"ship": entries}, HULL, name="mine", seed=SEED, runs=RUNS,
                     filters=()).summary
    lost_ours = sum(eng.evaluate(SEED, r, "ekf", "ship")["lost"] for r in RUNS if r != 4)
    assert s["runs_failed"][0] == 1
    assert s["runs_lost"][0] == lost_ours + 1
