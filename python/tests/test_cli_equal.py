"""The bindings give what the CLI gives on the same inputs: the same CSV bytes, and
columns equal to the CLI's CSV parsed (bit for bit: the library writes the shortest text
that round-trips)."""

import csv
import io
import math

import numpy as np
import pytest

import towed_tma as tt


def parse(text):
    """A CSV's columns as Python floats (empty cells NaN) or str."""
    rows = list(csv.reader(io.StringIO(text)))
    out = {}
    for j, name in enumerate(rows[0]):
        cells = [r[j] for r in rows[1:]]
        try:
            out[name] = [float(c) if c else math.nan for c in cells]
        except ValueError:
            out[name] = cells
    return out


def assert_columns_equal(cols, text):
    ref = parse(text)
    assert list(cols) == list(ref)
    for name, want in ref.items():
        got = cols[name]
        if isinstance(want[0], str):
            assert list(got) == want, name
        else:
            np.testing.assert_array_equal(np.asarray(got, dtype=float), np.array(want), name)


def test_embedded_scenarios_are_the_files(root):
    for sc, f in [(tt.Scenario.paper(), "paper.toml"),
                  (tt.Scenario.hull_benchmark(), "hull-benchmark.toml")]:
        assert sc.to_toml() == tt.Scenario.load(root / "scenarios" / f).to_toml()
    assert tt.Scenario.hull_benchmark().name == "hull-benchmark"


def test_to_toml_round_trips():
    sc = tt.Scenario.paper()
    assert tt.Scenario.from_toml(sc.to_toml()) == sc


def test_simulate_equals_cli(cli):
    text = tt.simulate(every_s=30, csv=True)
    assert text.encode() == cli("simulate", "--every", "30")
    assert_columns_equal(tt.simulate(every_s=30), text)


def test_simulate_overrides_and_nodes_equal_cli(cli):
    kw = dict(cable_links=2, array_links=1, drag="paper", added_mass=0.0, every_s=20,
              duration_s=600)
    text = tt.simulate(tt.Scenario.paper(), nodes=True, csv=True, **kw)
    want = cli("simulate", "--cable-links", 2, "--array-links", 1, "--drag", "paper",
               "--added-mass", 0, "--every", 20, "--duration", 600, "--nodes")
    assert text.encode() == want
    cols = tt.simulate(tt.Scenario.paper(), nodes=True, **kw)
    assert "node_0_x_m" in cols and cols["t_s"].dtype == np.float64
    assert_columns_equal(cols, text)
    # The same overrides through Scenario.replace.
    sc = tt.Scenario.paper().replace(cable_links=2, array_links=1, drag="paper",
                                     added_mass=0.0, every_s=20, duration_s=600)
    assert tt.simulate(sc, nodes=True, csv=True) == text


def test_wake_model_equals_cli(cli):
    assert tt.simulate(model="wake", every_s=60, csv=True).encode() == cli(
        "simulate", "--model", "wake", "--every", 60)


def test_measure_and_track_equal_cli(cli, root, tmp_path):
    sc_path = root / "scenarios" / "hull-benchmark.toml"
    text = tt.measure(sc_path, seed=7, run=3, with_sensor=True, csv=True)
    assert text.encode() == cli("measure", "--scenario", sc_path, "--seed", 7, "--run", 3,
                                "--with-sensor")
    f = tmp_path / "bearings.csv"
    f.write_text(text)
    for filt, sensor in [("ekf", None), ("ukf", "ship"), ("gsckf", "cable")]:
        args = ["track", "--bearings", f, "--scenario", sc_path, "--filter", filt]
        if sensor:
            args += ["--sensor", sensor]
        want = cli(*args)
        # From the file, from the measure() columns, and from its text.
        got = tt.track(f, sc_path, filter=filt, sensor=sensor, csv=True)
        assert got.encode() == want
        got = tt.track(tt.measure(sc_path, seed=7, run=3, with_sensor=True), sc_path,
                       filter=filt, sensor=sensor, csv=True)
        assert got.encode() == want
        assert_columns_equal(tt.track(text, sc_path, filter=filt, sensor=sensor),
                             want.decode())


def test_track_prior_pins_equal_cli(cli, tmp_path):
    f = tmp_path / "b.csv"
    f.write_text(tt.measure(seed=2, run=1, csv=True))
    want = cli("track", "--bearings", f, "--filter", "ukf", "--prior-range-m", 9000,
               "--prior-speed-kn", 6)
    assert tt.track(f, filter="ukf", prior_range_m=9000, prior_speed_kn=6,
                    csv=True).encode() == want


STUDY = ["--runs", 40, "--seed", 11, "--filters", "ekf,ukf", "--sensors", "ship,cable"]


def test_mc_equals_cli(cli, root, tmp_path):
    sc = root / "scenarios" / "hull-benchmark.toml"
    table = cli("mc", "--scenario", sc, *STUDY, "--threads", 2, "--quiet", "--out",
                tmp_path / "cli")
    st = tt.mc(sc, runs=40, seed=11, filters=["ekf", "ukf"], sensors="ship,cable",
               threads=1, out=tmp_path / "py")
    assert st.table.encode() == table
    for f in ["per_step.csv", "summary.csv", "study.toml"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    assert_columns_equal(st.summary, (tmp_path / "cli" / "summary.csv").read_text())
    assert_columns_equal(st.per_step, (tmp_path / "cli" / "per_step.csv").read_text())
    assert st.summary["runs"].dtype == np.int64
    assert st.runs == range(0, 40) and st.seed == 11


def test_shards_merge_to_the_unsharded_study(cli, root, tmp_path):
    sc = root / "scenarios" / "hull-benchmark.toml"
    whole = tt.mc(sc, runs=40, seed=11, filters=["ekf", "ukf"], sensors=["ship", "cable"])
    dirs = []
    for i in (1, 2, 3):
        d = tmp_path / f"shard-{i}"
        tt.mc(sc, runs=40, seed=11, filters=["ekf", "ukf"], sensors=["ship", "cable"],
              shard=(i, 3), out=d)
        dirs.append(d)
    merged = tt.merge(dirs, out=tmp_path / "merged")
    assert merged.summary_csv() == whole.summary_csv()
    assert merged.per_step_csv() == whole.per_step_csv()
    assert merged.table == whole.table
    # And the CLI's merge of the Python shards gives the same files.
    cli("merge", *dirs, "--out", tmp_path / "cli-merged")
    for f in ["per_step.csv", "summary.csv", "study.toml"]:
        assert (tmp_path / "merged" / f).read_bytes() == \
            (tmp_path / "cli-merged" / f).read_bytes()


def test_scenario_set_reaches_any_field(cli, tmp_path):
    sc = tt.Scenario.hull_benchmark().set("tracker.prior_range_m", 7000.0)
    assert "prior_range_m = 7000.0" in sc.to_toml()
    f = tmp_path / "s.toml"
    f.write_text(sc.to_toml())
    assert tt.measure(sc, 4, 2, csv=True).encode() == cli("measure", "--scenario", f,
                                                           "--seed", 4, "--run", 2)
    st = tt.mc(sc, runs=12, seed=4, filters="ekf", sensors="ship")
    assert st.table.encode() == cli("mc", "--scenario", f, "--runs", 12, "--seed", 4,
                                    "--filters", "ekf", "--sensors", "ship", "--quiet",
                                    "--out", tmp_path / "o")


def test_pandas_frames_when_asked():
    pd = pytest.importorskip("pandas")
    df = tt.mc(tt.Scenario.hull_benchmark(), runs=12, filters="ekf", sensors="ship",
               frame=True).summary
    assert isinstance(df, pd.DataFrame)
    assert list(df["filter"]) == ["ekf"]


def test_track_bearing_sigma_equals_cli(cli, tmp_path):
    f = tmp_path / "b.csv"
    f.write_text(tt.measure(seed=2, run=1, csv=True))
    want = cli("track", "--bearings", f, "--filter", "ekf", "--bearing-sigma-deg", 2)
    assert tt.track(f, filter="ekf", bearing_sigma_deg=2.0, csv=True).encode() == want
