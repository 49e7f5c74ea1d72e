"""towed_tma: Python bindings of the towed-tma library.

Towed cable-array dynamics coupled with bearing-only target motion analysis: the cable
engine (``simulate``), the trackers (``measure``, ``track``), the Monte Carlo harness
(``mc``, ``merge``) and a bring-your-own-filter path (``engagement(...).runs(...)`` and
``score``) that scores a Python tracker on exactly the draws, with exactly the metrics and
paired comparisons, of the Rust harness.

Every function is a thin layer over the Rust library (the same code the ``towed-tma`` CLI
runs); tables are the CLI's CSV columns, as a dict of NumPy arrays (or a pandas DataFrame
with ``frame=True``, or when ``towed_tma.FRAMES`` is set and pandas is installed).

Conventions (the library's, docs/tracking.md): x east, y north, metres, seconds; the state
is ``[x, y, vx, vy]``; bearings inside a run (``bearings_rad``) are *mathematical* radians
(counter-clockwise from east, ``atan2(dy, dx)``) measured at the true sensor, in (-pi, pi];
the CSV columns use the CLI's units (nautical degrees, knots) as their names say.

Bad input raises ``InputError`` (a ``ValueError`` and a ``TypeError``) or ``ValueError``,
naming the argument, with the library's message; a numerical failure raises
``RuntimeError``.
"""

from __future__ import annotations

import numbers
import os
import warnings
from typing import Iterable, Iterator, Mapping, Optional, Sequence, Union

from . import _native


def _np():
    """numpy, imported on first use: a study that only writes its directory never pays for
    the import (a few tenths of a second)."""
    import numpy

    return numpy

__all__ = [
    "Scenario",
    "Engagement",
    "Study",
    "InputError",
    "simulate",
    "measure",
    "track",
    "mc",
    "merge",
    "score",
    "engagement",
    "builtin_filters",
    "sensor_models",
    "FRAMES",
]

__version__ = _native.__version__

Scenario = _native.Scenario
Engagement = _native.Engagement

#: Return pandas DataFrames instead of dicts of arrays by default (when pandas is installed).
FRAMES = False

PathLike = Union[str, os.PathLike]


class InputError(ValueError, TypeError):
    """A bad argument: its type or its value. Both a ``ValueError`` and a ``TypeError``."""


def builtin_filters() -> list:
    """The built-in tracker names (``ekf``, ``ukf``, ...), in the registry's order."""
    return list(_native.builtin_filters())


def sensor_models() -> list:
    """The sensor-position model names (``ship``, ``wake``, ``cable``, ...)."""
    return list(_native.sensor_models())


# ----------------------------------------------------------------------------- checks


def _int(name: str, v, lo: int = 0) -> int:
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise InputError(f"argument '{name}': must be an integer (got {type(v).__name__})")
    v = int(v)
    if v < lo:
        raise InputError(f"argument '{name}': must be at least {lo} (got {v})")
    return v


def _float(name: str, v) -> Optional[float]:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise InputError(f"argument '{name}': must be a number (got {type(v).__name__})")
    return float(v)


def _scenario(name: str, sc) -> "Scenario":
    if sc is None:
        return Scenario.paper()
    if isinstance(sc, Scenario):
        return sc
    if isinstance(sc, (str, os.PathLike)):
        return Scenario.load(os.fspath(sc))
    raise InputError(
        f"argument '{name}': must be a Scenario or a path to a scenario file "
        f"(got {type(sc).__name__})"
    )


def _names(name: str, v) -> str:
    """A list of names (or one comma-separated string) as the comma-separated string the
    library parses."""
    if isinstance(v, str):
        return v
    try:
        items = list(v)
    except TypeError:
        raise InputError(
            f"argument '{name}': must be a list of names or a comma-separated string "
            f"(got {type(v).__name__})"
        ) from None
    for x in items:
        if not isinstance(x, str):
            raise InputError(
                f"argument '{name}': every entry must be a str (got {type(x).__name__})"
            )
    if not items:
        raise InputError(f"argument '{name}': needs at least one name")
    return ",".join(items)


def _table(columns: dict, frame: Optional[bool]):
    """Columns (lists of str become NumPy str arrays) as a dict or a pandas DataFrame."""
    np = _np()
    out = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in columns.items()}
    if frame is None:
        frame = FRAMES
    if frame:
        try:
            import pandas as pd
        except ImportError:
            if frame is True and FRAMES is False:
                raise InputError("argument 'frame': pandas is not installed") from None
            return out
        return pd.DataFrame(out)
    return out


def _columns(text: str, frame: Optional[bool]):
    return _table(_native.csv_columns(text), frame)


_OVERRIDES = (
    "cable_links",
    "array_links",
    "drag",
    "added_mass",
    "method",
    "dimensions",
    "tol",
    "dt_s",
    "every_s",
    "duration_s",
)


def _with_overrides(sc: "Scenario", overrides: dict) -> "Scenario":
    unknown = sorted(set(overrides) - set(_OVERRIDES))
    if unknown:
        raise InputError(
            f"argument '{unknown[0]}': not an override (allowed: {', '.join(_OVERRIDES)})"
        )
    kw = {k: v for k, v in overrides.items() if v is not None}
    if not kw:
        return sc
    for k in ("cable_links", "array_links", "dimensions"):
        if k in kw:
            kw[k] = _int(k, kw[k], 1)
    for k in ("added_mass", "tol", "dt_s", "every_s", "duration_s"):
        if k in kw:
            kw[k] = _float(k, kw[k])
    for k in ("drag", "method"):
        if k in kw and not isinstance(kw[k], str):
            raise InputError(f"argument '{k}': must be a str (got {type(kw[k]).__name__})")
    return sc.replace(**kw)


# ------------------------------------------------------------------------- simulation


def simulate(
    scenario=None,
    *,
    every_s: Optional[float] = None,
    duration_s: Optional[float] = None,
    model: str = "cable",
    nodes: bool = False,
    csv: bool = False,
    frame: Optional[bool] = None,
    **overrides,
):
    """``towed-tma simulate``: the towed cable and array behind the ship.

    ``scenario`` a Scenario or a path (default: the embedded paper scenario); ``every_s``
    and ``duration_s`` the output interval and span (default: the scenario's); ``model``
    ``cable`` (the dynamics) or ``wake`` (laid on the ship's past track); ``nodes`` adds
    every node's position (``node_K_x_m``, ``node_K_y_m``); further keywords replace the
    scenario's values (``cable_links``, ``array_links``, ``drag``, ``added_mass``,
    ``method``, ``tol``, ``dt_s``). Returns the CSV's columns (``t_s``, ``ship_x_m``, ...),
    or its text with ``csv=True``.
    """
    sc = _scenario("scenario", scenario)
    sc = _with_overrides(sc, dict(overrides, every_s=every_s, duration_s=duration_s))
    if not isinstance(model, str):
        raise InputError(f"argument 'model': must be a str (got {type(model).__name__})")
    text = _native.simulate_csv(sc, model, bool(nodes))
    return text if csv else _columns(text, frame)


def measure(
    scenario=None,
    seed: int = 1,
    run: int = 0,
    *,
    with_sensor: bool = False,
    csv: bool = False,
    frame: Optional[bool] = None,
):
    """``towed-tma measure``: run ``run`` of a study with seed ``seed``: its noisy bearings
    and truth in ``track``'s input format (columns ``t_s``, ``bearing_deg``, ``ship_x_m``,
    ...; ``sensor_x_m``, ``sensor_y_m`` with ``with_sensor``)."""
    sc = _scenario("scenario", scenario)
    text = _native.measure_csv(sc, _int("seed", seed), _int("run", run), bool(with_sensor))
    return text if csv else _columns(text, frame)


def _bearings_text(bearings) -> tuple:
    """A bearings CSV's text and name from a path, CSV text, or a table of columns."""
    if isinstance(bearings, os.PathLike) or (
        isinstance(bearings, str) and "\n" not in bearings
    ):
        path = os.fspath(bearings)
        try:
            with open(path, encoding="utf-8") as f:
                return f.read(), path
        except OSError as e:
            raise InputError(f"argument 'bearings': {path}: {e.strerror}") from None
    if isinstance(bearings, str):
        return bearings, "<bearings>"
    np = _np()
    if hasattr(bearings, "to_dict") and hasattr(bearings, "columns"):  # a DataFrame
        bearings = {c: np.asarray(bearings[c]) for c in bearings.columns}
    if isinstance(bearings, Mapping):
        cols = list(bearings)
        data = [np.asarray(bearings[c], dtype=float) for c in cols]
        n = {len(d) for d in data}
        if len(n) != 1:
            raise InputError("argument 'bearings': columns of different lengths")
        lines = [",".join(cols)]
        # repr of a float is the shortest text that round-trips, as the library writes.
        for row in zip(*data):
            lines.append(",".join("" if np.isnan(v) else repr(float(v)) for v in row))
        return "\n".join(lines) + "\n", "<bearings>"
    raise InputError(
        "argument 'bearings': must be a path, CSV text, or a table of columns "
        f"(got {type(bearings).__name__})"
    )


def track(
    bearings,
    scenario=None,
    *,
    filter: str = "gsckf",
    sensor: Optional[str] = None,
    prior_range_m: Optional[float] = None,
    prior_speed_kn: Optional[float] = None,
    bearing_sigma_deg: Optional[float] = None,
    strict: bool = False,
    csv: bool = False,
    frame: Optional[bool] = None,
):
    """``towed-tma track``: the built-in tracker ``filter`` on recorded bearings.

    ``bearings`` a CSV path, CSV text, or a table of columns (e.g. ``measure(...)``'s);
    ``sensor`` ``ship``, ``wake``, ``cable`` or ``recorded`` (default, as the CLI: recorded
    when the bearings have ``sensor_x_m,sensor_y_m``, else cable). The CLI's warnings (unit
    plausibility, a ship track extended) are Python warnings; ``strict=True`` makes the
    plausibility findings a ``ValueError`` (``--strict``). The other tuning flags of the CLI
    are the scenario keys they are named after: ``scenario.set("tracker.prior_range_sigma_m",
    ...)``. Returns the ``track``
    CSV's columns (``t_s``, ``x_m``, ``y_m``, ..., ``nis``; NaN where the CSV cell is
    empty)."""
    sc = _scenario("scenario", scenario)
    text, name = _bearings_text(bearings)
    if not isinstance(filter, str):
        raise InputError(f"argument 'filter': must be a str (got {type(filter).__name__})")
    if sensor is not None and not isinstance(sensor, str):
        raise InputError(f"argument 'sensor': must be a str (got {type(sensor).__name__})")
    out, notes = _native.track_csv(
        sc,
        text,
        name,
        filter,
        sensor,
        _float("prior_range_m", prior_range_m),
        _float("prior_speed_kn", prior_speed_kn),
        _float("bearing_sigma_deg", bearing_sigma_deg),
        bool(strict),
    )
    for n in notes:
        warnings.warn(f"track: {n}", stacklevel=2)
    return out if csv else _columns(out, frame)


# ---------------------------------------------------------------------------- studies


class Study:
    """A study's results: ``summary`` and ``per_step`` (the CSVs' columns), ``table`` (what
    ``towed-tma mc`` prints), ``write(dir)`` (the directory ``mc --out`` writes)."""

    def __init__(self, report, frame: Optional[bool] = None):
        self._report = report
        self._frame = frame

    @property
    def summary(self):
        """``summary.csv``'s columns (one row per tracker x sensor model)."""
        return _columns(self._report.summary_csv(), self._frame)

    @property
    def per_step(self):
        """``per_step.csv``'s columns (one row per tracker x sensor model x sample)."""
        return _columns(self._report.per_step_csv(), self._frame)

    @property
    def table(self) -> str:
        """The table ``towed-tma mc`` prints (with the paired comparisons)."""
        return self._report.table()

    def summary_csv(self) -> str:
        return self._report.summary_csv()

    def per_step_csv(self) -> str:
        return self._report.per_step_csv()

    @property
    def seed(self) -> int:
        return self._report.seed

    @property
    def runs(self) -> range:
        return range(*self._report.runs)

    @property
    def scenario(self) -> "Scenario":
        return self._report.scenario

    def write(self, out: PathLike) -> None:
        """Writes ``per_step.csv``, ``summary.csv`` and ``study.toml`` into ``out``."""
        self._report.write(os.fspath(out))

    def __repr__(self) -> str:
        return f"Study(seed={self.seed}, runs={self.runs})"


def _shard(shard):
    if shard is None:
        return None
    try:
        i, k = shard
    except (TypeError, ValueError):
        raise InputError(
            f"argument 'shard': must be a pair (i, k) with 1 <= i <= k (got {shard!r})"
        ) from None
    return _int("shard", i, 1), _int("shard", k, 1)


def mc(
    scenario=None,
    *,
    runs: int = 1000,
    seed: int = 1,
    filters: Union[str, Sequence[str]] = ("ekf", "ukf", "gsckf"),
    sensors: Union[str, Sequence[str]] = ("ship", "wake", "cable"),
    threads: Optional[int] = None,
    shard: Optional[tuple] = None,
    out: Optional[PathLike] = None,
    plan: bool = False,
    frame: Optional[bool] = None,
) -> Study:
    """``towed-tma mc``: a Monte Carlo study (the same defaults as the CLI).

    ``shard=(i, k)`` runs only shard i of k (1-based) of the ``runs``-run study, as
    ``--shard i/k``; ``merge`` joins the shards into the unsharded study, bit for bit.
    ``threads`` defaults to all cores (results do not depend on it). ``out`` writes the
    study directory, as ``--out``. The GIL is released while the study runs.
    """
    sc = _scenario("scenario", scenario)
    threads = 0 if threads is None else _int("threads", threads, 1)
    report = _native.mc(
        sc,
        _int("runs", runs, 1),
        _int("seed", seed),
        _names("filters", filters),
        _names("sensors", sensors),
        threads,
        _shard(shard),
        None if out is None else os.fspath(out),
        bool(plan),
    )
    return Study(report, frame)


def merge(dirs: Iterable[PathLike], *, out: Optional[PathLike] = None,
          frame: Optional[bool] = None) -> Study:
    """``towed-tma merge``: shard directories merged into the unsharded study (written to
    ``out`` when given)."""
    if isinstance(dirs, (str, os.PathLike)):
        dirs = [dirs]
    try:
        paths = [os.fspath(d) for d in dirs]
    except TypeError:
        raise InputError("argument 'dirs': must be a list of directories") from None
    st = Study(_native.merge(paths), frame)
    if out is not None:
        st.write(out)
    return st


# ------------------------------------------------------------ bring your own filter


class _EngagementRuns:
    """``engagement(scenario)``: the runs of a study as the Rust harness draws them."""

    def __init__(self, scenario):
        self.scenario = _scenario("scenario", scenario)
        self.native = Engagement(self.scenario)

    @property
    def times(self):
        return self.native.times

    @property
    def bearing_sd_rad(self) -> float:
        return self.native.bearing_sd_rad

    @property
    def process_noise_m2_s3(self) -> float:
        return self.native.process_noise_m2_s3

    @property
    def track_loss_m(self) -> float:
        return self.native.track_loss_m

    def transition(self, dt: float):
        """The trackers' transition matrix F(dt) (nearly constant velocity)."""
        return self.native.transition(_float("dt", dt))

    def process_noise(self, dt: float):
        """The trackers' process noise covariance Q(dt)."""
        return self.native.process_noise(_float("dt", dt))

    def run(self, seed: int, run: int, sensors=("ship", "wake", "cable")) -> dict:
        """One run: ``t_s``, ``truth`` (n, 4), ``bearings_rad`` (n,), ``bearing_sd_rad``,
        ``true_sensor`` (n, 2) and ``sensors[name]`` with ``positions`` (n, 2) (where a
        tracker using that model is told the sensor is), ``prior`` (the drawn means and the
        standard deviations) and ``x0``, ``P0`` (the initial Gaussian every built-in
        Gaussian filter starts from)."""
        return self.native.run(_int("seed", seed), _int("run", run), _names("sensors", sensors))

    def runs(self, seed: int, runs, sensors=("ship", "wake", "cable")) -> Iterator[dict]:
        """Yields ``run(seed, i)`` for every i of ``runs`` (a range, or a count)."""
        if isinstance(runs, numbers.Integral) and not isinstance(runs, bool):
            runs = range(int(runs))
        if not isinstance(runs, range):
            raise InputError(
                f"argument 'runs': must be a range or a count (got {type(runs).__name__})"
            )
        seed = _int("seed", seed)
        names = _names("sensors", sensors)
        for i in runs:
            yield self.native.run(seed, _int("runs", i), names)

    def evaluate(self, seed: int, run: int, filter: str = "ekf", sensor: str = "cable") -> dict:
        """A built-in tracker on one run: ``t_s``, ``means``, ``covs`` and its metrics
        ``pos_err_m``, ``vel_err_mps``, ``nees``, ``nis`` (NaN at sample 0), ``lost``."""
        return self.native.evaluate(_int("seed", seed), _int("run", run), filter, sensor)

    def score_run(self, seed: int, run: int, means, covs, nis=None) -> dict:
        """A user's track of one run scored with the study's metrics (as ``evaluate``)."""
        means, covs, nis = _estimate_arrays(means, covs, nis)
        return self.native.score_run(_int("seed", seed), _int("run", run), means, covs, nis)


def engagement(scenario=None) -> _EngagementRuns:
    """The engagement of a scenario (default: the paper scenario), for a user's own
    tracker: ``engagement(sc).runs(seed, range(n))`` yields each run's truth, bearings,
    assumed sensor positions and prior exactly as the Rust harness draws them."""
    return _EngagementRuns(scenario)


def _estimate_arrays(means, covs, nis):
    np = _np()
    try:
        means = np.ascontiguousarray(means, dtype=np.float64)
        covs = np.ascontiguousarray(covs, dtype=np.float64)
        if nis is not None:
            nis = np.ascontiguousarray(nis, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise InputError(f"argument 'estimates': not float arrays ({e})") from None
    return means, covs, nis


def score(
    estimates: Mapping[str, Sequence],
    scenario=None,
    *,
    name: str = "user",
    seed: int = 1,
    runs=None,
    filters: Union[str, Sequence[str]] = ("ekf",),
    sensors: Optional[Sequence[str]] = None,
    threads: Optional[int] = None,
    frame: Optional[bool] = None,
) -> Study:
    """Scores a user's per-run estimates as the row ``name`` of a study beside the built-in
    ``filters`` (none: ``filters=()``), on the same draws (``seed``, ``runs``): the same
    sums, table, CSVs and paired comparisons as ``mc``.

    ``estimates`` maps each sensor model to one entry per run of ``runs`` (a range; default
    ``range(len(entries))``): ``None`` for a run the user's tracker failed on (counted as
    lost and failed), else ``(means, covs)`` or ``(means, covs, nis)`` with means (n, 4),
    covs (n, 4, 4) and nis (n,) over the engagement's n samples (row 0 the initial
    estimate). Without ``nis`` the row's NIS sums are 0 (a warning says so). The sensor models scored are
    ``sensors`` (default: the keys of ``estimates``). A sensor model is recognised in the
    harness by its sensor positions: two models with identical positions in a scenario
    (a hull-mounted sensor) are scored with the estimates of the first listed.
    """
    sc = _scenario("scenario", scenario)
    if not isinstance(estimates, Mapping):
        raise InputError(
            "argument 'estimates': must map sensor model names to per-run entries "
            f"(got {type(estimates).__name__})"
        )
    if sensors is None:
        sensors = list(estimates)
    sensors = _names("sensors", sensors)
    if not isinstance(name, str) or not name:
        raise InputError("argument 'name': must be a non-empty str")
    lengths = {len(v) for v in estimates.values()}
    if runs is None:
        if len(lengths) != 1:
            raise InputError("argument 'estimates': sensor models with different run counts")
        runs = range(lengths.pop())
    if isinstance(runs, numbers.Integral) and not isinstance(runs, bool):
        runs = range(int(runs))
    if not isinstance(runs, range) or runs.step != 1:
        raise InputError("argument 'runs': must be a range with step 1, or a count")
    conv = {}
    missing_nis = 0
    for s, entries in estimates.items():
        if not isinstance(s, str):
            raise InputError("argument 'estimates': keys must be sensor model names (str)")
        row = []
        for e in entries:
            if e is None:
                row.append(None)
                continue
            if not isinstance(e, (tuple, list)) or len(e) not in (2, 3):
                raise InputError(
                    "argument 'estimates': each run is None, (means, covs) or "
                    "(means, covs, nis)"
                )
            row.append(_estimate_arrays(e[0], e[1], e[2] if len(e) == 3 else None))
            if row[-1][2] is None:
                missing_nis += 1
        conv[s] = row
    if missing_nis:
        warnings.warn(
            f"score: {missing_nis} run(s) of '{name}' have no nis: their NIS counts as 0, "
            "so the row's ANIS is not the filter's",
            stacklevel=2,
        )
    filters = "" if (not isinstance(filters, str) and len(filters) == 0) else _names(
        "filters", filters)
    threads = 0 if threads is None else _int("threads", threads, 1)
    report = _native.score(
        sc,
        conv,
        name,
        _int("seed", seed),
        (_int("runs", runs.start), _int("runs", runs.stop)),
        filters,
        sensors,
        threads,
    )
    return Study(report, frame)
