"""One planning trial's specification: what Table 1, goals and sweep hand to a worker.

:class:`TrialSpec` is the only form of a trial job's parameters: each experiment builds its
specs, the runner's job params are :meth:`TrialSpec.to_json` (what the resume check hashes), and
:class:`~robots.experiments.trial.TrialWorker` reads them back with :meth:`TrialSpec.from_json`,
which rejects an unknown key or a bad value by name, before any planning.

Failure policy (the same for every experiment): a trial whose worker raises (or dies twice) is
recorded as failed with its error, the other trials run on, and the results folder is written
with the failed trials named and counted (Table 1's report and ``trials.json``'s
``failures``, goals' rows with ``exec_reason`` "trial failed: ...", the sweep's
``failed_jobs``); the command then exits 1 (the Python API returns ``n_failed``). A failed trial
is never a successful one nor silently dropped, and one bad trial does not discard the others.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from ..exceptions import RobotError
from ..sim import ExecutionConfig
from .trial import PlannerSettings, TaskSetup, execution_config, rollout_config

_REQUIRED = ("setup", "planner", "seed")
_OPTIONAL = ("settings", "goal", "target", "execution", "rollout", "labels")
KEYS = _REQUIRED + _OPTIONAL
"""The keys of a trial specification's JSON (the first three required)."""


def _bad(name: str, text: str) -> RobotError:
    return RobotError(f"trial specification {name}: {text}")


def _vector(name: str, v: Any, n: int | None) -> tuple[float, ...]:
    if isinstance(v, str | bytes | Mapping) or not isinstance(v, Sequence):
        raise _bad(name, f"expected a list of numbers; got {v!r}")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, int | float) or not math.isfinite(x):
            raise _bad(name, f"{x!r} is not a finite number")
        out.append(float(x))
    if n is not None and len(out) != n:
        raise _bad(name, f"expected {n} numbers; got {len(out)}")
    return tuple(out)


@dataclass(frozen=True)
class TrialSpec:
    """One planning trial (frozen; every field checked at construction).

    Attributes:
        setup: the task's setup (:class:`~robots.experiments.trial.TaskSetup`).
        planner: a name in :data:`robots.experiments.planner_registry.PLANNERS`.
        seed: the planner's seed, an integer in [0, 2**63).
        settings: the planner settings.
        goal: (dim,) goal configuration [rad] instead of ``setup.goal``, or None.
        target: (3,) task-frame target of the execution's error [m], or None (where the goal
            configuration puts it).
        execution: the continuous execution's settings, or None (no execution).
        rollout: :class:`~robots.sim.RolloutConfig` fields overriding the worker's rollout
            settings for this trial, or None.
        labels: copied into the record first (``{"trial": 3}``, a sweep's grid point): names
            to JSON scalars.
    """

    setup: TaskSetup
    planner: str
    seed: int
    settings: PlannerSettings = field(default_factory=PlannerSettings)
    goal: tuple[float, ...] | None = None
    target: tuple[float, ...] | None = None
    execution: ExecutionConfig | None = None
    rollout: Mapping[str, Any] | None = None
    labels: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from .planner_registry import get

        if not isinstance(self.setup, TaskSetup):
            raise _bad("setup", f"expected a TaskSetup; got {self.setup!r}")
        if not isinstance(self.planner, str):
            raise _bad("planner", f"expected a name; got {self.planner!r}")
        get(self.planner)  # an unknown planner names the registered ones
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**63:
            raise _bad("seed", f"expected an integer in [0, 2**63); got {s!r}")
        if not isinstance(self.settings, PlannerSettings):
            raise _bad("settings", f"expected PlannerSettings; got {self.settings!r}")
        if self.goal is not None:
            object.__setattr__(self, "goal", _vector("goal", self.goal, len(self.setup.start)))
        if self.target is not None:
            object.__setattr__(self, "target", _vector("target", self.target, 3))
        if self.execution is not None and not isinstance(self.execution, ExecutionConfig):
            raise _bad("execution", f"expected an ExecutionConfig or None; got {self.execution!r}")
        if self.rollout is not None:
            if not isinstance(self.rollout, Mapping):
                raise _bad("rollout", f"expected a table of settings; got {self.rollout!r}")
            rollout_config(self.rollout)  # an unknown or bad rollout setting is named here
            object.__setattr__(self, "rollout", dict(self.rollout))
        if not isinstance(self.labels, Mapping):
            raise _bad("labels", f"expected a table; got {self.labels!r}")
        for k, v in self.labels.items():
            if not isinstance(k, str) or not (v is None or isinstance(v, str | int | float)):
                raise _bad("labels", f"{k!r}: {v!r} is not a name and a JSON scalar")
        object.__setattr__(self, "labels", dict(self.labels))

    def to_json(self) -> dict[str, Any]:
        """The runner job's params: plain JSON, the setup without its training timings and
        cache flags (:meth:`TaskSetup.job_json`), so that a resume never depends on the cache."""
        return {
            "setup": self.setup.job_json(),
            "planner": self.planner,
            "seed": self.seed,
            "settings": self.settings.to_json(),
            "goal": None if self.goal is None else list(self.goal),
            "target": None if self.target is None else list(self.target),
            "execution": None if self.execution is None else asdict(self.execution),
            "rollout": None if self.rollout is None else dict(self.rollout),
            "labels": dict(self.labels),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> TrialSpec:
        """A spec from :meth:`to_json`'s form; missing optional keys take their defaults.

        Raises:
            RobotError: not a table, a missing required key, an unknown key or a bad value,
                named.
        """
        if not isinstance(data, Mapping):
            raise RobotError(f"a trial specification is a table of {list(KEYS)}; got {data!r}")
        unknown = sorted(set(data) - set(KEYS))
        if unknown:
            raise RobotError(
                f"unknown trial specification key(s) {unknown}; known: {list(KEYS)}"
            )
        missing = [k for k in _REQUIRED if k not in data]
        if missing:
            raise RobotError(f"trial specification: missing key(s) {missing}")
        setup = data["setup"]
        if not isinstance(setup, Mapping):
            raise _bad("setup", f"expected a table; got {setup!r}")
        execution = data.get("execution")
        if execution is not None and not isinstance(execution, Mapping):
            raise _bad("execution", f"expected a table or null; got {execution!r}")
        return cls(
            setup=TaskSetup.from_json(setup),
            planner=data["planner"],
            seed=data["seed"],
            settings=PlannerSettings.from_json(data.get("settings")),
            goal=data.get("goal"),
            target=data.get("target"),
            execution=None if execution is None else execution_config(execution),
            rollout=data.get("rollout"),
            labels=data.get("labels") or {},
        )


__all__ = ["TrialSpec", "KEYS"]
