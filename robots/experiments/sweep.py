"""`mrrt sweep`: planners (default cRRT and mRRT) over a grid of named settings, with a summary
and ratio plots.

A sweep is a grid (the Cartesian product of one list of values per named setting) run for
chosen tasks and planners, ``trials`` seeded trials per point. Trial ``i`` of every task, point
and planner uses planner seed ``seed + i``, so that the planners and the grid points are
compared on the same seeds. The grid comes from a TOML (or YAML, where PyYAML is installed)
file, from ``--grid NAME=V1,V2,...`` flags, or from both (a flag replaces the file's axis)::

    # robots/data/ablations/default.toml (shipped: `mrrt sweep default`)
    tasks = ["step", "kick"]        # shipped names or demonstration files
    planners = ["cRRT", "mRRT"]     # the first is the ratios' baseline unless `baseline` names one
    trials = 10
    seed = 0

    [grid]
    step_scale = [0.5, 1, 2]
    goal_bias = [0.05, 0.1, 0.2]

A one-valued axis is a fixed setting (in every job, in no plot). The named settings
(:data:`SETTINGS`) are the planner settings (the fields of
``robots.experiments.planner_settings.PlannerSettings`` whose metadata make them sweepable:
all but ``max_time_s``, a wall-time budget that would make records depend on the machine),
``n_demos`` (the manifold is trained on the first ``n`` demonstrations, the original first) and
the evaluator's thresholds (``robots.sim.RolloutConfig`` fields). Every name and value is checked
before any work.

Outputs, written as one result set (:class:`robots.runner.ResultSet`) in ``--out``:
``records.jsonl`` (the runner's records), ``points.csv`` (a row per task x point x planner),
``report.md`` (a table per task: a row per grid point and planner with the ratios of its means
to the baseline planner's; ``--baseline``, default the first planner) and
``ratios_<setting>.png`` for each swept setting (the ratios against the setting's values, one
line per task and planner; the other settings are marginalised: the means pool every trial at
that value).
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import RobotError
from ..runner import check_job_count
from .planner_choice import DEFAULT_PLANNERS

SHIPPED_DIR = Path(__file__).resolve().parents[1] / "data" / "ablations"
RATIO_METRICS = (
    ("n_samples", "samples"),
    ("n_invalid", "invalid samples"),
    ("wall_time_s", "wall time"),
)  # (points.csv column stem, label) of the ratios of each planner to the baseline
MAX_GRID_POINTS = 10_000
"""The most points a grid may have; counted from the axes' lengths before any is listed."""
MAX_GRID_FILE_BYTES = 1 << 20
"""The largest grid file read (1 MiB; the shipped ablation is 0.5 kB)."""


class SweepError(RobotError, ValueError):
    """A sweep's grid, tasks or planners are invalid (``mrrt sweep`` exits with status 2)."""


# ---------------------------------------------------------------------------------------------
# named settings


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise SweepError(f"{name}={value!r}: expected a number, not a boolean")
    if isinstance(value, int | float):
        v = float(value)
    elif isinstance(value, str):
        try:
            v = float(value.strip())
        except ValueError:
            raise SweepError(f"{name}={value!r}: expected a number") from None
    else:
        raise SweepError(f"{name}={value!r}: expected a number")
    if not math.isfinite(v):
        raise SweepError(f"{name}={value!r}: expected a finite number")
    return v


def _positive(name: str, value: Any) -> float:
    v = _number(name, value)
    if v <= 0:
        raise SweepError(f"{name}={value!r}: expected a number > 0")
    return v


def _probability(name: str, value: Any) -> float:
    v = _number(name, value)
    if not 0 <= v <= 1:
        raise SweepError(f"{name}={value!r}: expected a number in [0, 1]")
    return v


def _positive_int(name: str, value: Any) -> int:
    v = _number(name, value)
    if v != int(v) or v < 1:
        raise SweepError(f"{name}={value!r}: expected an integer >= 1")
    return int(v)


def _choice(*options: Any) -> Callable[[str, Any], Any]:
    def parse(name: str, value: Any) -> Any:
        if not isinstance(value, bool):
            for o in options:
                if value == o or (isinstance(value, str) and value.strip() == str(o)):
                    return o
        raise SweepError(f"{name}={value!r}: expected one of {list(options)}")

    return parse


@dataclass(frozen=True)
class Setting:
    """A setting a sweep can vary.

    Attributes:
        name: its name in grid files and ``--grid`` flags.
        kind: where it goes: ``"planner"`` (a ``PlannerSettings`` field, job param
            ``settings``), ``"demos"`` (the training set, ``prepare_task(trajectories=...)``) or
            ``"rollout"`` (a ``RolloutConfig`` field, job param ``rollout``).
        parse: ``(name, value) -> value``: a flag's text or a file's value, checked; raises
            :class:`SweepError`.
        help: what it is, with its unit.
    """

    name: str
    kind: str
    parse: Callable[[str, Any], Any] = field(repr=False)
    help: str


_CHECKS = {"positive": _positive, "probability": _probability, "positive_int": _positive_int}
"""The value checks a :class:`PlannerSettings` field's ``"sweep"`` metadata names."""


def _settings() -> dict[str, Setting]:
    from .planner_settings import PlannerSettings

    s = [
        Setting(name, "planner", _choice(*check) if isinstance(check, tuple) else _CHECKS[check],
                help)  # fmt: skip
        for name, (check, help) in PlannerSettings.sweepable().items()
    ]
    s.append(Setting("n_demos", "demos", _positive_int, "demonstrations trained on"))
    rollout = {
        "motion_time": "servo motion per expansion [s]",
        "settle_time": "settling after it [s]",
        "fall_height": "root below this is a fall [m]",
        "fall_tilt_deg": "tilt above this is a fall [deg]",
        "max_tilt_deg": "tilt above this is invalid [deg]",
        "max_gyro": "root angular rate above this is invalid [rad/s]",
        "settle_speed": "joint speed at the end above this: not settled [rad/s]",
        "settle_gyro": "root angular rate at the end above this: not settled [rad/s]",
        "max_speed": "the servos' velocity clamp [rad/s]",
    }
    s += [Setting(k, "rollout", _positive, h) for k, h in rollout.items()]
    s.append(Setting("max_airborne_steps", "rollout", _positive_int, "5 ms steps without support"))
    return {x.name: x for x in s}


SETTINGS: dict[str, Setting] = _settings()
"""The settings a sweep can vary, by name."""


def setting(name: str) -> Setting:
    """The setting called ``name``; :class:`SweepError` lists the valid names otherwise."""
    try:
        return SETTINGS[name]
    except KeyError:
        raise SweepError(
            f"unknown setting {name!r}; valid settings: {', '.join(sorted(SETTINGS))}"
        ) from None


def format_value(v: Any) -> str:
    """A value as it appears in job ids, tables and plots: ``0.5``, ``1``, ``3000``, ``box``."""
    if isinstance(v, float):
        text = f"{v:g}"
        return text if float(text) == v else repr(v)
    return str(v)


# ---------------------------------------------------------------------------------------------
# the grid


@dataclass(frozen=True)
class Grid:
    """A grid over named settings: the Cartesian product of one value list per axis.

    Attributes:
        axes: ``((name, (value, ...)), ...)`` in the order given; values checked and distinct.
    """

    axes: tuple[tuple[str, tuple[Any, ...]], ...] = ()

    def __post_init__(self):
        axes = []
        seen = set()
        for name, values in self.axes:
            spec = setting(name)
            if name in seen:
                raise SweepError(f"setting {name!r} is given twice")
            seen.add(name)
            if isinstance(values, str | bytes) or not isinstance(values, Sequence):
                values = (values,)
            if not values:
                raise SweepError(f"setting {name!r} has no values")
            if len(values) > MAX_GRID_POINTS:
                raise SweepError(f"setting {name!r} has {len(values):,} values; a grid has at "
                                 f"most {MAX_GRID_POINTS:,} points")  # fmt: skip
            parsed = tuple(spec.parse(name, v) for v in values)
            if len(set(parsed)) != len(parsed):
                raise SweepError(f"setting {name!r} repeats a value: {list(values)}")
            axes.append((name, parsed))
        object.__setattr__(self, "axes", tuple(axes))
        if self.n_points > MAX_GRID_POINTS:
            sizes = " x ".join(str(len(v)) for _, v in axes)
            raise SweepError(
                f"the grid has {sizes} = {self.n_points:,} points; at most {MAX_GRID_POINTS:,}"
            )

    @property
    def n_points(self) -> int:
        """The number of grid points (1 for an empty grid), without listing them."""
        return math.prod(len(v) for _, v in self.axes)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.axes)

    @property
    def swept(self) -> tuple[str, ...]:
        """The axes with more than one value (the others are fixed settings)."""
        return tuple(n for n, v in self.axes if len(v) > 1)

    def values(self, name: str) -> tuple[Any, ...]:
        return dict(self.axes)[name]

    def points(self) -> list[dict[str, Any]]:
        """Every grid point, the last axis varying fastest; ``[{}]`` for an empty grid."""
        names = self.names
        combos = itertools.product(*(v for _, v in self.axes))
        return [dict(zip(names, combo, strict=True)) for combo in combos]

    def label(self, point: Mapping[str, Any]) -> str:
        """A point's readable, stable name: ``step_scale=0.5,goal_bias=0.05`` (``default``)."""
        return ",".join(f"{n}={format_value(point[n])}" for n in self.names) or "default"

    def replace(self, other: Grid) -> Grid:
        """This grid with ``other``'s axes replacing (or appended to) its own."""
        mine = dict(self.axes)
        mine.update(other.axes)
        return Grid(tuple(mine.items()))

    def to_json(self) -> dict[str, list]:
        return {n: list(v) for n, v in self.axes}


def parse_grid_flag(text: str) -> tuple[str, tuple[Any, ...]]:
    """``"step_scale=0.5,1,2"`` -> ``("step_scale", (0.5, 1.0, 2.0))``, checked.

    Raises:
        argparse.ArgumentTypeError: not ``NAME=V1,V2,...``, an unknown name (the message lists
            the valid ones) or a bad value (named).
    """
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name or not values.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=V1,V2,...; got {text!r}")
    try:
        grid = Grid(((name, tuple(v for v in values.split(","))),))
    except SweepError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return grid.axes[0]


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: tasks x grid points x planners x trials.

    Attributes:
        tasks: shipped task names or demonstration files.
        planners: planner names (the registry ``robots.experiments.planner_registry``), in the
            report's order.
        baseline: the planner the ratios are taken against (one of ``planners``); None: the
            first planner.
        grid: the grid.
        trials: seeded trials per task, point and planner (>= 1).
        seed: trial ``i`` uses planner seed ``seed + i``.
    """

    tasks: tuple[str, ...] = ("step", "kick")
    planners: tuple[str, ...] = DEFAULT_PLANNERS
    grid: Grid = field(default_factory=Grid)
    trials: int = 10
    seed: int = 0
    baseline: str | None = None

    def __post_init__(self):
        for name in ("tasks", "planners"):
            v = getattr(self, name)
            if isinstance(v, str) or not isinstance(v, Sequence) or not v:
                raise SweepError(f"{name} must be a non-empty list; got {v!r}")
            if not all(isinstance(x, str) and x for x in v):
                raise SweepError(f"{name} must be names; got {v!r}")
            if len(set(v)) != len(v):
                raise SweepError(f"{name} repeats a name: {list(v)}")
            object.__setattr__(self, name, tuple(v))
        if self.baseline is None:
            object.__setattr__(self, "baseline", self.planners[0])
        elif self.baseline not in self.planners:
            raise SweepError(f"baseline {self.baseline!r} is not among the planners "
                             f"{list(self.planners)}")  # fmt: skip
        if not isinstance(self.grid, Grid):
            raise SweepError(f"grid must be a Grid; got {type(self.grid).__name__}")
        for name, lo in (("trials", 1), ("seed", 0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise SweepError(f"{name} must be an integer >= {lo}; got {v!r}")
        if self.seed + self.trials >= 2**63:
            raise SweepError(f"seed + trials must be < 2**63; got {self.seed} + {self.trials}")
        n = (len(self.tasks), self.grid.n_points, len(self.planners), self.trials)
        try:
            check_job_count(
                math.prod(n), "{} tasks x {} grid points x {} planners x {} trials".format(*n)
            )
        except RobotError as e:
            raise SweepError(str(e)) from None


FILE_KEYS = ("tasks", "planners", "baseline", "trials", "seed", "grid")


def shipped_grids() -> list[str]:
    """Names of the shipped grid files (``robots/data/ablations/<name>.toml``)."""
    return sorted(p.stem for p in SHIPPED_DIR.glob("*.toml"))


def resolve_grid_file(source: str | os.PathLike) -> Path:
    """A grid file's path: a path, or a shipped grid's name (``"default"``)."""
    s = os.fspath(source)
    p = Path(s)
    if p.is_file():
        return p
    if "/" not in s and os.sep not in s and (SHIPPED_DIR / f"{s}.toml").is_file():
        return SHIPPED_DIR / f"{s}.toml"
    raise SweepError(f"grid file {s!r} not found (nor a shipped grid: {shipped_grids()})")


def _read_yaml(path: Path, text: str) -> Any:
    """A YAML grid file's content, refusing anchors and aliases: a grid never needs them, and
    nested aliases expand exponentially ("billion laughs")."""
    try:
        import yaml
    except ImportError:
        raise SweepError(f"{path}: YAML grid files need PyYAML; use TOML") from None
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        anchor = getattr(event, "anchor", None)
        if isinstance(event, yaml.AliasEvent) or anchor is not None:
            mark = event.start_mark
            raise SweepError(
                f"{path}, line {mark.line + 1}: YAML anchors and aliases (&{anchor}, *{anchor}) "
                "are not allowed in a grid file; write the values out"
            )
    return yaml.safe_load(text)


def read_grid_file(source: str | os.PathLike) -> dict[str, Any]:
    """The keys of a grid file (TOML; YAML with PyYAML), checked: ``grid`` as a :class:`Grid`.

    Raises:
        SweepError: a missing or unparsable file, an unknown key, setting or bad value.
    """
    path = resolve_grid_file(source)
    try:
        if not path.is_file():
            raise SweepError(f"{path}: not a regular file")
        with path.open("rb") as f:  # bounded: a file that grows or lies about its size too
            data = f.read(MAX_GRID_FILE_BYTES + 1)
        if len(data) > MAX_GRID_FILE_BYTES:
            raise SweepError(f"{path}: more than {MAX_GRID_FILE_BYTES:,} bytes; a grid file "
                             f"has at most {MAX_GRID_FILE_BYTES:,}")  # fmt: skip
        text = data.decode("utf-8-sig")
        if path.suffix in (".yaml", ".yml"):
            raw = _read_yaml(path, text)
        else:
            import tomllib

            raw = tomllib.loads(text)
    except SweepError:
        raise
    except Exception as e:  # tomllib.TOMLDecodeError, yaml.YAMLError, OSError, UnicodeError
        where = " ".join(str(e).split())  # the whole message, with its line and column
        raise SweepError(f"{path}: cannot read the grid file: {where}") from None
    if not isinstance(raw, dict):
        raise SweepError(f"{path}: expected a table of {FILE_KEYS}")
    unknown = sorted(set(raw) - set(FILE_KEYS))
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {unknown}; valid keys: {list(FILE_KEYS)}")
    out = dict(raw)
    grid = raw.get("grid", {})
    if not isinstance(grid, dict):
        raise SweepError(f"{path}: [grid] must be a table of setting = [values]")
    try:
        out["grid"] = Grid(tuple(grid.items()))
    except SweepError as e:
        raise SweepError(f"{path}: {e}") from None
    for key in ("tasks", "planners"):
        if key in out and isinstance(out[key], str):
            out[key] = [out[key]]
    from .cli_common import PLANNER_NAMES  # the command line's spellings (any case) too

    def registered(name):
        return PLANNER_NAMES.get(name.lower(), name) if isinstance(name, str) else name

    if isinstance(out.get("planners"), list):
        out["planners"] = [registered(p) for p in out["planners"]]
    if "baseline" in out:
        out["baseline"] = registered(out["baseline"])
    return out


# ---------------------------------------------------------------------------------------------
# jobs


@dataclass(frozen=True)
class JobInfo:
    """Where a job sits in the sweep (kept beside its job, not in the worker's params)."""

    task: str
    point: int
    planner: str
    trial: int


def job_id(task: str, label: str, planner: str, trial: int) -> str:
    """``"step/step_scale=0.5,goal_bias=0.05/mRRT/trial-003"``."""
    return f"{task}/{label}/{planner}/trial-{trial:03d}"


def split_point(point: Mapping[str, Any]) -> tuple[dict, int | None, dict]:
    """A point's planner settings, its ``n_demos`` (None: all) and its rollout overrides."""
    planner, rollout, n_demos = {}, {}, None
    for name, v in point.items():
        kind = SETTINGS[name].kind
        if kind == "planner":
            planner[name] = v
        elif kind == "rollout":
            rollout[name] = v
        else:
            n_demos = v
    return planner, n_demos, rollout


def build_jobs(spec: SweepSpec, task_names: Sequence[str], setups: Mapping[tuple, Any]):
    """The sweep's jobs, task x point x planner x trial, and a :class:`JobInfo` per job id.

    Args:
        spec: the sweep.
        task_names: the tasks' names (ids), in ``spec.tasks`` order.
        setups: ``(task index, n_demos) -> TaskSetup``.
    """
    from ..runner import Job
    from .trial import PlannerSettings
    from .trial_spec import TrialSpec

    jobs, info = [], {}
    points = spec.grid.points()
    for ti, name in enumerate(task_names):
        for pi, point in enumerate(points):
            planner_point, n_demos, rollout = split_point(point)
            settings = PlannerSettings(**planner_point)
            setup = setups[ti, n_demos]
            label = spec.grid.label(point)
            for planner in spec.planners:
                for trial in range(spec.trials):
                    trial_spec = TrialSpec(setup, planner, spec.seed + trial, settings,
                                           rollout=rollout or None,
                                           labels={"point": label, "trial": trial})  # fmt: skip
                    jid = job_id(name, label, planner, trial)
                    jobs.append(Job(jid, trial_spec.to_json()))
                    info[jid] = JobInfo(name, pi, planner, trial)
    return jobs, info


# ---------------------------------------------------------------------------------------------
# summary


def _mean(xs: Sequence[float]) -> float:
    xs = [float(x) for x in xs if x is not None and math.isfinite(float(x))]
    return sum(xs) / len(xs) if xs else math.nan


def trial_wall_time(record: Mapping[str, Any], fallback: float = math.nan) -> float:
    """A trial's wall time [s]: the planner's (the record's ``planning_time_s``), else the
    runner's measure of the job."""
    for key in ("planning_time_s", "wall_time_s"):
        v = record.get(key)
        if isinstance(v, int | float) and not isinstance(v, bool):
            return float(v)
    return fallback


POINT_COLUMNS = (
    "trials", "failed_jobs", "successes", "success_rate", "n_samples", "n_invalid",
    "tree_size", "path_length", "wall_time_s",
)  # fmt: skip


def summarise(spec: SweepSpec, task_names: Sequence[str], records, info) -> list[dict[str, Any]]:
    """A row per task x grid point x planner: counts and means.

    ``n_samples``, ``n_invalid``, ``tree_size`` and ``wall_time_s`` are means over every
    finished trial (a failed run costs its whole budget); ``path_length`` is the mean over
    successful trials. Jobs whose worker failed are counted in ``failed_jobs`` only.
    """
    groups: dict[tuple, list] = {}
    failed: dict[tuple, int] = {}
    for r in records:
        i = info.get(r.job_id)
        if i is None:
            continue
        key = (i.task, i.point, i.planner)
        if r.ok:
            groups.setdefault(key, []).append((r.record, r.wall_time_s))
        else:
            failed[key] = failed.get(key, 0) + 1
    rows = []
    points = spec.grid.points()
    for task in task_names:
        for pi, point in enumerate(points):
            for planner in spec.planners:
                key = (task, pi, planner)
                g = groups.get(key, [])
                ok = [rec for rec, _ in g if rec.get("success")]
                row = {"task": task, "point": spec.grid.label(point), "planner": planner}
                row.update({n: point[n] for n in spec.grid.names})
                row.update(
                    trials=len(g),
                    failed_jobs=failed.get(key, 0),
                    successes=len(ok),
                    success_rate=len(ok) / len(g) if g else math.nan,
                    n_samples=_mean([rec.get("n_samples") for rec, _ in g]),
                    n_invalid=_mean([rec.get("n_invalid") for rec, _ in g]),
                    tree_size=_mean([rec.get("tree_size") for rec, _ in g]),
                    path_length=_mean([rec.get("path_length") for rec in ok]),
                    wall_time_s=_mean([trial_wall_time(rec, w) for rec, w in g]),
                )
                rows.append(row)
    return rows


def _ratio(a: float, b: float) -> float:
    return a / b if b and math.isfinite(a) and math.isfinite(b) else math.nan


def ratio_rows(spec: SweepSpec, rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per task x point x planner other than the baseline: the ratios of its means of
    :data:`RATIO_METRICS` to the baseline's (``spec.baseline``), in ``spec.planners`` order.
    Each row holds ``planner``, ``baseline``, ``success`` and ``success_baseline``, and per
    metric ``<key>``, ``<key>_baseline`` and ``<key>_ratio``. Empty for one planner."""
    by = {(r["task"], r["point"], r["planner"]): r for r in rows}
    base = spec.baseline
    out = []
    for r in rows:
        if r["planner"] != base:
            continue
        for p in spec.planners:
            if p == base:
                continue
            m = by[r["task"], r["point"], p]
            row = {"task": r["task"], "point": r["point"]}
            row.update({n: r[n] for n in spec.grid.names})
            row.update(planner=p, baseline=base, success=m["success_rate"],
                       success_baseline=r["success_rate"])  # fmt: skip
            for key, _ in RATIO_METRICS:
                row[key] = m[key]
                row[f"{key}_baseline"] = r[key]
                row[f"{key}_ratio"] = _ratio(m[key], r[key])
            out.append(row)
    return out


def marginal_ratios(spec, task_names, records, info, axis: str) -> dict[str, dict]:
    """For each task, each planner other than the baseline and each value of ``axis``: the
    ratios of its means over every trial at that value to the baseline's (the other settings
    marginalised: their points pooled equally).

    Returns:
        ``{task: {planner: {metric: [ratio per value of axis]}}}``.
    """
    points = spec.grid.points()
    values = spec.grid.values(axis)
    acc: dict[tuple, list] = {}
    for r in records:
        i = info.get(r.job_id)
        if i is None or not r.ok:
            continue
        v = points[i.point][axis]
        rec = r.record
        acc.setdefault((i.task, v, i.planner), []).append(
            {
                "n_samples": rec.get("n_samples"),
                "n_invalid": rec.get("n_invalid"),
                "wall_time_s": trial_wall_time(rec, r.wall_time_s),
            }  # fmt: skip
        )
    out: dict[str, dict] = {}
    for task in task_names:
        out[task] = {}
        for p in spec.planners:
            if p == spec.baseline:
                continue
            out[task][p] = {}
            for key, _ in RATIO_METRICS:
                ratios = []
                for v in values:
                    m = _mean([x[key] for x in acc.get((task, v, p), [])])
                    c = _mean([x[key] for x in acc.get((task, v, spec.baseline), [])])
                    ratios.append(_ratio(m, c))
                out[task][p][key] = ratios
    return out


def _fmt(v: Any, digits: int = 2) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "–"
        return f"{v:.{digits}f}"
    return format_value(v)


def points_csv(spec: SweepSpec, rows: Sequence[Mapping[str, Any]]) -> str:
    cols = ["task", "point", *spec.grid.names, "planner", *POINT_COLUMNS]
    buf = io.StringIO()
    w = csv.DictWriter(buf, cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(
            {k: ("" if isinstance(r[k], float) and math.isnan(r[k]) else r[k]) for k in cols}
        )
    return buf.getvalue()


def report_markdown(spec, task_names, rows, ratios, summary, plots, wall_s: float) -> str:
    """The sweep's report: what ran, then a table per task with a row per grid point and
    planner other than the baseline (its means, the baseline's and their ratios)."""
    from .planner_choice import check_records_planners

    check_records_planners(rows, spec.planners, "the sweep report")
    base = spec.baseline
    lines = ["# Sweep", ""]
    grid = ", ".join(f"{n} ∈ {{{', '.join(map(format_value, v))}}}" for n, v in spec.grid.axes)
    lines += [
        f"- Tasks: {', '.join(task_names)}; planners: {', '.join(spec.planners)} (baseline "
        f"{base}); {spec.trials} trials per point (seeds {spec.seed}.."
        f"{spec.seed + spec.trials - 1}).",
        f"- Grid: {grid or 'none (the default settings)'}; {len(spec.grid.points())} points, "
        f"{summary.n_jobs} jobs ({summary.n_resumed} resumed, {summary.n_failed} failed).",
        f"- Runner {summary.backend}, {summary.workers} workers; wall time {wall_s:.0f} s.",
        "- Samples, invalid samples and wall time are means over every trial (a failed run "
        f"counts its whole budget); ratio = the planner's mean / {base}'s mean; success = "
        "successes/trials.",
        "",
    ]
    names = list(spec.grid.names)
    if ratios:
        for task in task_names:
            lines += [f"## {task}", ""]
            head = [*names, "planner", "success", f"success {base}"]
            for _, label in RATIO_METRICS:
                head += [label, f"{label} {base}", f"{label} ratio"]
            lines.append("| " + " | ".join(head) + " |")
            lines.append("|" + "---|" * len(head))
            for r in ratios:
                if r["task"] != task:
                    continue
                cells = [format_value(r[n]) for n in names]
                cells += [r["planner"], _fmt(r["success"]), _fmt(r["success_baseline"])]
                for key, _ in RATIO_METRICS:
                    d = 2 if key.endswith("_s") else 1
                    cells += [_fmt(r[key], d), _fmt(r[f"{key}_baseline"], d)]
                    cells.append(_fmt(r[f"{key}_ratio"]))
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
    else:
        lines += [f"Ratios need a planner besides {base}; the means are in `points.csv`.", ""]
    if plots:
        lines += ["## Ratio plots (other settings marginalised)", ""]
        lines += [f"![{p}]({p})" for p in plots]
        lines.append("")
    lines += ["Files: `points.csv` (a row per task x point x planner), `records.jsonl`.", ""]
    return "\n".join(lines)


def plot_ratios(spec, task_names, records, info, axis: str, path: Path) -> None:
    """``path``: each planner's ratios to the baseline against ``axis``'s values, one line per
    task and planner, a panel per metric; other settings marginalised (see
    :func:`marginal_ratios`)."""
    from matplotlib.figure import Figure  # no pyplot: no backend, no global figure list

    values = spec.grid.values(axis)
    numeric = all(isinstance(v, int | float) for v in values)
    xs = list(values) if numeric else list(range(len(values)))
    data = marginal_ratios(spec, task_names, records, info, axis)
    fig = Figure(figsize=(4 * len(RATIO_METRICS), 3.4))
    axes = fig.subplots(1, len(RATIO_METRICS))
    for ax, (key, label) in zip(axes, RATIO_METRICS, strict=True):
        several = len(spec.planners) > 2
        for task in task_names:
            for p, by_metric in data[task].items():
                ax.plot(xs, by_metric[key], marker="o", label=f"{task} {p}" if several else task)
        ax.axhline(1.0, color="grey", lw=0.8, ls="--")
        others = [p for p in spec.planners if p != spec.baseline]
        name = "/".join(others) if len(others) < 3 else "planner"
        ax.set_title(f"{name}/{spec.baseline} {label}")
        ax.set_xlabel(axis)
        if numeric and min(xs) > 0 and max(xs) / min(xs) >= 4:
            ax.set_xscale("log")
        ax.set_xticks(xs, [format_value(v) for v in values])
        ax.minorticks_off()  # a log axis's minor labels would overlay the values
        ax.set_ylim(bottom=0)
    axes[0].set_ylabel("ratio (other settings pooled)")
    axes[-1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


# ---------------------------------------------------------------------------------------------
# the command


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``mrrt sweep`` flags."""
    from .cli_common import (
        add_planner_arguments,
        add_runner_arguments,
        output_dir,
        positive_int,
        results_dir,
        seed,
    )

    p.description = (
        "Planners (default cRRT and mRRT) over a grid of named settings: records, points.csv, "
        "report.md with each planner's ratios to the baseline's per grid point, and ratio plots "
        "against each swept setting."
    )
    p.add_argument(
        "grid_file",
        nargs="?",
        metavar="GRID",
        help="a TOML (or YAML) grid file, or the name of a shipped one: "
        f"{', '.join(shipped_grids())}; the flags below override its keys",
    )
    p.add_argument(
        "--grid",
        action="append",
        type=parse_grid_flag,
        default=[],
        metavar="NAME=V1,V2,...",
        help="a grid axis (repeatable; replaces the file's axis of that name); settings: "
        + ", ".join(sorted(SETTINGS)),
    )
    p.add_argument("--tasks", nargs="+", help="shipped task names or demonstration files")
    add_planner_arguments(p)
    p.add_argument(
        "--trials", type=positive_int,
        help=f"trials per point and planner (default {SweepSpec.trials})",
    )
    p.add_argument(
        "--seed", type=seed, help=f"trial i uses planner seed SEED + i (default {SweepSpec.seed})"
    )
    p.add_argument(
        "--out", type=results_dir, default=Path("results/sweep"),
        help="results folder: new, empty, or an earlier result set (default results/sweep)"
    )
    p.add_argument(
        "--cache",
        type=output_dir,
        default=None,
        help="trained manifolds (default: the output's work folder, .<out>.work/models)",
    )
    add_runner_arguments(p)


def spec_from_args(args: argparse.Namespace) -> SweepSpec:
    """The sweep of parsed flags and the grid file they name (flags win).

    Raises:
        SweepError: anything invalid, named.
    """
    keys: dict[str, Any] = {}
    if args.grid_file is not None:
        keys = read_grid_file(args.grid_file)
    grid = keys.pop("grid", Grid())
    flags = Grid(tuple(args.grid)) if args.grid else Grid()
    for name in ("tasks", "planners", "baseline", "trials", "seed"):
        v = getattr(args, name, None)
        if v is not None:
            keys[name] = v
    return SweepSpec(grid=grid.replace(flags), **keys)


def check_spec(spec: SweepSpec):
    """Load the tasks and check planners, planner settings, rollout settings and ``n_demos``
    against them; returns the tasks. Cheap: nothing is trained.

    Raises:
        SweepError: naming the bad task, planner or value.
    """
    from ..demonstrations import as_task
    from ..sim import RolloutConfig
    from .planner_registry import get

    for p in spec.planners:
        try:
            get(p)
        except RobotError as e:
            raise SweepError(str(e)) from None
    tasks = []
    for t in spec.tasks:
        try:
            tasks.append(as_task(t))
        except (RobotError, OSError) as e:
            raise SweepError(f"task {t!r}: {e}") from None
    names = [t.name for t in tasks]
    if len(set(names)) != len(names):
        raise SweepError(f"two tasks share a name: {names}; rename a demonstration file's task")
    from .trial import PlannerSettings

    for point in spec.grid.points():
        planner, n_demos, rollout = split_point(point)
        label = spec.grid.label(point)
        try:
            PlannerSettings(**planner)
            RolloutConfig(**rollout)
        except (RobotError, ValueError, TypeError) as e:
            raise SweepError(f"grid point {label}: {e}") from None
        for t in tasks:
            n = len(t.demonstrations.trajectories)
            if n_demos is not None and n_demos > n:
                raise SweepError(f"n_demos={n_demos}: task {t.name!r} has only {n} demonstrations")
    return tasks


def _error(msg: str) -> int:
    print(f"mrrt sweep: error: {msg}", file=sys.stderr)
    return 2


def main(args: argparse.Namespace) -> int:
    """Run ``mrrt sweep`` with parsed flags.

    Returns:
        The exit status: 0 done, 1 done but some jobs failed (in the records and
        ``points.csv``'s ``failed_jobs``), 2 invalid input (nothing run, nothing written), or
        the interrupt's status after SIGINT/SIGTERM (the records kept for ``--resume``).
    """
    from ..runner import OutputDirError, ResultSet, RunInterrupted, RunnerError, check_output_dir
    from .cli_common import runner_config

    t0 = time.perf_counter()
    try:
        spec = spec_from_args(args)
        tasks = check_spec(spec)
        check_output_dir(args.out)
        if args.address is not None and args.runner != "ray":
            raise SweepError("--address needs --runner ray")
    except (SweepError, OutputDirError) as e:
        return _error(str(e))
    try:
        out = ResultSet(args.out)
    except OutputDirError as e:
        return _error(str(e))
    with out:
        from .trial import TrialWorker, prepare_task, task_driver

        cache = Path(args.cache) if args.cache is not None else out.work / "models"
        names = [t.name for t in tasks]
        n_points = len(spec.grid.points())
        print(
            f"sweep: {', '.join(names)} x {n_points} points x {', '.join(spec.planners)} x "
            f"{spec.trials} trials -> {out.out}",
            file=sys.stderr,
        )
        robots: dict = {}  # each task's robot, loaded once
        demo_counts = sorted({split_point(p)[1] for p in spec.grid.points()}, key=str)
        setups = {}
        for ti, task in enumerate(tasks):
            for n in demo_counts:  # a model per task and n_demos, trained (or loaded) once
                trajectories = None if n is None else range(n)
                drv = task_driver(task)
                if drv.name not in robots:
                    robots[drv.name] = drv.load()
                setups[ti, n] = prepare_task(
                    task, cache, robot=robots[drv.name], trajectories=trajectories
                )
        jobs, info = build_jobs(spec, names, setups)
        cfg = runner_config(args, out.records_path)
        try:
            from ..runner import run_jobs

            summary = run_jobs(jobs, TrialWorker, cfg)
        except RunInterrupted as e:
            out.abort()
            print(f"mrrt sweep: {e}; rerun with --resume to finish", file=sys.stderr)
            return e.exit_code
        except RunnerError as e:
            out.abort()
            from .cli_common import error_text

            return _error(error_text(e))
        rows = summarise(spec, names, summary.records, info)
        ratios = ratio_rows(spec, rows)
        out.write_text("points.csv", points_csv(spec, rows))
        out.write_json(
            "sweep.json",
            {
                "tasks": list(spec.tasks),
                "task_names": names,
                "planners": list(spec.planners),
                "baseline": spec.baseline,
                "trials": spec.trials,
                "seed": spec.seed,
                "grid": spec.grid.to_json(),
                "n_jobs": summary.n_jobs,
                "n_failed": summary.n_failed,
                "n_resumed": summary.n_resumed,
                "backend": summary.backend,
                "workers": summary.workers,
                "run_time_s": summary.wall_time_s,
            },
        )
        plots = []
        if ratios:
            for axis in spec.grid.swept:
                name = f"ratios_{axis}.png"
                plot_ratios(spec, names, summary.records, info, axis, out.path(name))
                plots.append(name)
        wall = time.perf_counter() - t0
        report = report_markdown(spec, names, rows, ratios, summary, plots, wall)
        out.commit(report)
    print(report)
    print(
        f"done: {summary.n_ok} ok, {summary.n_failed} failed, {summary.n_resumed} resumed "
        f"in {wall:.0f} s -> {out.out}",
        file=sys.stderr,
    )
    return 0 if summary.n_failed == 0 else 1


def _standalone(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="mrrt sweep")
    add_arguments(p)
    return main(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(_standalone())


__all__ = [
    "SETTINGS",
    "Setting",
    "Grid",
    "SweepSpec",
    "SweepError",
    "parse_grid_flag",
    "read_grid_file",
    "shipped_grids",
    "build_jobs",
    "summarise",
    "ratio_rows",
    "marginal_ratios",
    "add_arguments",
    "main",
]
