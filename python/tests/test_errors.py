"""Bad input from Python is a Python exception naming the argument, with the library's
message: never a crash of the interpreter."""

import subprocess
import sys

import numpy as np
import pytest

import towed_tma as tt

HULL = tt.Scenario.hull_benchmark()


def test_wrong_types_name_the_argument():
    with pytest.raises(ValueError, match="argument 'runs': must be an integer"):
        tt.mc(HULL, runs="ten")
    with pytest.raises(TypeError, match="argument 'seed'"):
        tt.measure(HULL, seed=1.5)
    with pytest.raises(ValueError, match="argument 'scenario': must be a Scenario or a path"):
        tt.mc(42, runs=3)
    with pytest.raises(ValueError, match="argument 'filters': every entry must be a str"):
        tt.mc(HULL, runs=3, filters=["ekf", 3])
    with pytest.raises(ValueError, match="argument 'cable_links': must be an integer"):
        tt.simulate(cable_links="many")
    with pytest.raises(ValueError, match="argument 'shard': must be a pair"):
        tt.mc(HULL, runs=3, shard=2)


def test_unknown_filter_names_the_argument_and_the_allowed_names():
    with pytest.raises(ValueError, match=r"argument 'filters': unknown filter 'kalman' "
                                         r"\(allowed: ekf, ukf"):
        tt.mc(HULL, runs=3, filters=["ekf", "kalman"])
    with pytest.raises(ValueError, match="argument 'filter': unknown filter 'kalman'"):
        tt.track(tt.measure(HULL), HULL, filter="kalman")
    with pytest.raises(ValueError, match="argument 'filter': engagement: tracker: no built-in"):
        tt.engagement(HULL).evaluate(1, 0, filter="kalman")
    with pytest.raises(ValueError, match="argument 'sensors': unknown sensor model 'hull'"):
        tt.mc(HULL, runs=3, sensors="hull")


def test_missing_scenario_path_names_the_argument():
    with pytest.raises(ValueError, match="argument 'path': no/such/scenario.toml: "):
        tt.Scenario.load("no/such/scenario.toml")
    with pytest.raises(ValueError, match="argument 'path': no/such.toml"):
        tt.mc("no/such.toml", runs=3)
    with pytest.raises(ValueError, match="argument 'bearings': no/such.csv"):
        tt.track("no/such.csv")


def test_bad_values_carry_the_library_message():
    with pytest.raises(ValueError, match="argument 'shard': must be I/K with 1 <= I <= K"):
        tt.mc(HULL, runs=10, shard=(4, 3))
    with pytest.raises(ValueError, match="argument 'shard': 20 shards of 10 runs"):
        tt.mc(HULL, runs=10, shard=(1, 20))
    with pytest.raises(ValueError, match="argument 'runs': must be at least 1"):
        tt.mc(HULL, runs=0)
    with pytest.raises(ValueError, match="argument 'drag': unknown drag law 'stokes'"):
        tt.simulate(drag="stokes")
    with pytest.raises(ValueError, match="argument 'every_s': must be a finite number > 0"):
        tt.simulate(every_s=-1)
    with pytest.raises(ValueError, match=r"<string>: cable.drag: unknown variant `stokes`"):
        tt.Scenario.from_toml(HULL.to_toml().replace('drag = "morison"', 'drag = "stokes"'))
    with pytest.raises(ValueError, match=r"tracker.prior_range_m: must be a finite number > 0"):
        HULL.set("tracker.prior_range_m", -5.0)
    with pytest.raises(ValueError, match="argument 'field': 'cable.sections\\[9\\].links'"):
        HULL.set("cable.sections[9].links", 3)
    with pytest.raises(ValueError, match="argument 'bearings': <bearings>: line 1"):
        tt.track("t_s,nothing\n0,1\n", HULL)
    with pytest.raises(ValueError, match="argument 'dirs': .*study.toml"):
        tt.merge(["no/such/dir"])


def test_bad_estimates_name_the_argument():
    e = tt.engagement(HULL)
    n = len(e.times)
    with pytest.raises(ValueError, match=r"argument 'means': means must have shape \(30, 4\)"):
        e.score_run(1, 0, np.zeros((n, 3)), np.zeros((n, 4, 4)))
    with pytest.raises(ValueError, match="argument 'covs': NEES: estimate covariance"):
        e.score_run(1, 0, np.zeros((n, 4)), np.zeros((n, 4, 4)))
    with pytest.raises(ValueError, match="argument 'estimates': no estimates for sensor model"):
        tt.score({"ship": [None]}, HULL, sensors=["ship", "cable"], runs=range(1))
    with pytest.raises(ValueError, match="argument 'estimates': 'ship' has 1 runs for the 2"):
        tt.score({"ship": [None]}, HULL, runs=range(2))
    with pytest.raises(ValueError, match="argument 'name': 'ekf' is a built-in"):
        tt.score({"ship": [None]}, HULL, name="ekf")


def test_interpreter_survives_every_error():
    """Every error case above in a fresh interpreter: it exits normally (no abort, no
    segfault), having caught each exception."""
    code = (
        "import towed_tma as tt\n"
        "calls = [lambda: tt.mc(runs='x'), lambda: tt.mc(filters='nope', runs=2),\n"
        "         lambda: tt.Scenario.load('/nonexistent.toml'), lambda: tt.simulate(drag=1),\n"
        "         lambda: tt.mc(runs=5, shard=(9, 3)), lambda: tt.merge([]),\n"
        "         lambda: tt.engagement().score_run(1, 0, [[1]], [[1]])]\n"
        "n = 0\n"
        "for c in calls:\n"
        "    try:\n"
        "        c()\n"
        "    except (ValueError, TypeError):\n"
        "        n += 1\n"
        "print(n)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "7"


def test_implausible_units_warn_or_refuse_with_strict():
    m = tt.measure(HULL, 1, 0)
    m["bearing_deg"] = np.radians(m["bearing_deg"])  # radians in a degrees column
    with pytest.warns(UserWarning, match="bearing_deg"):
        tt.track(m, HULL, filter="ekf")
    with pytest.raises(ValueError, match="argument 'bearings': <bearings>: bearing_deg: .*strict"):
        tt.track(m, HULL, filter="ekf", strict=True)
