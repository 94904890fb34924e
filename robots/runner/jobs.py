"""Jobs, the worker contract, the runner's config and its results (records and a summary)."""

from __future__ import annotations

import hashlib
import json
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import RunnerError

BACKENDS = ("local", "ray")
TIMING_SUFFIX = "_time_s"
MAX_JOBS = 100_000
"""The most jobs one run takes. A trial's record is about 10 kB, so this bounds the records
file to about 1 GB and the job list to well under that in memory; an experiment checks its job
count against it before building any job (:func:`check_job_count`)."""


def canonical_json(value: Any) -> str:
    """The one JSON text of ``value`` used for hashing: sorted keys, no spaces, no NaN."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def params_hash(params: Mapping[str, Any]) -> str:
    """A 16-hex-digit SHA-256 prefix of the canonical JSON of ``params``."""
    return hashlib.sha256(canonical_json(params).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Job:
    """One unit of work: an id unique within its sweep and JSON-serialisable parameters.

    ``params`` is normalised through JSON (tuples become lists), so that a worker sees the same
    values in-process, in a pool worker and in a Ray actor.

    Args:
        id: the job's name, e.g. ``"step/mrrt/trial-003"``; keys the records file.
        params: what the worker needs to run the job; JSON-serialisable, finite floats only.
    """

    id: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.id, str) or not self.id:
            raise RunnerError(f"Job.id must be a non-empty string, got {self.id!r}")
        if not isinstance(self.params, Mapping):
            raise RunnerError(f"Job {self.id!r}: params must be a mapping, got {type(self.params)}")
        try:
            text = canonical_json(dict(self.params))
        except (TypeError, ValueError) as e:
            raise RunnerError(
                f"Job {self.id!r}: params must be JSON-serialisable with finite floats ({e})"
            ) from None
        object.__setattr__(self, "params", json.loads(text))

    @property
    def params_hash(self) -> str:
        return params_hash(self.params)

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "params": self.params}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Job:
        return cls(data["id"], data["params"])


class Worker(ABC):
    """The worker contract: ``setup`` once per worker process, then ``run`` per job.

    A worker class (or any picklable zero-argument callable returning a worker) is given to
    :func:`robots.runner.run_jobs`. With the local pool and with Ray the class is pickled by
    reference, so it must live at module level in an importable module.
    """

    def setup(self, context: Any) -> None:  # noqa: B027  (optional hook)
        """Load what every job shares (the robot, models) once per worker process.

        Args:
            context: the ``context`` given to ``run_jobs``; picklable.
        """

    @abstractmethod
    def run(self, job: Job) -> dict[str, Any]:
        """Run one job and return a JSON-serialisable record.

        Keys ending in ``_time_s`` (at any depth) are timings: they are left out when records of
        two runs are compared. Everything else must depend on ``job.params`` only.
        """

    def close(self) -> None:  # noqa: B027  (optional hook)
        """Release what ``setup`` acquired; called once when the worker stops normally."""


@dataclass(frozen=True)
class RunnerConfig:
    """How to run a sweep.

    Args:
        backend: ``"local"`` (a spawn process pool on this machine) or ``"ray"``.
        workers: number of worker processes or Ray actors (>= 1). With ``"local"`` and 1 worker
            the jobs run in this process unless ``isolate`` is set.
        address: Ray only: ``"auto"`` or a cluster address (``"ray://host:10001"``,
            ``"host:6379"``); None starts a local Ray instance with ``workers`` CPUs and stops it
            at the end.
        records_path: the JSON-lines file every record is appended to as it arrives; None keeps
            records in memory only (then ``resume`` is impossible).
        resume: keep the finished records of ``records_path`` and run only the missing (and
            failed) jobs; False starts a fresh file, replacing an existing one.
        retries: how many times a job whose worker died is run again before it is recorded as
            failed (>= 0).
        progress: show a tqdm bar (jobs done, failures, ETA) on stderr.
        sweep: the sweep's identity written in the records file and checked on resume; None
            uses a hash of all job ids and params (then resuming with a changed job list is
            refused). Name the sweep to be able to add jobs to it later.
        isolate: with ``"local"`` and 1 worker, run it in a child process anyway (crash
            isolation and retries); ignored otherwise.
    """

    backend: str = "local"
    workers: int = 1
    address: str | None = None
    records_path: str | Path | None = None
    resume: bool = False
    retries: int = 1
    progress: bool = True
    sweep: str | None = None
    isolate: bool = False

    def __post_init__(self):
        if self.backend not in BACKENDS:
            raise RunnerError(f"backend={self.backend!r} is not one of {BACKENDS}")
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise RunnerError(f"workers={self.workers!r} must be an integer >= 1")
        if isinstance(self.retries, bool) or not isinstance(self.retries, int) or self.retries < 0:
            raise RunnerError(f"retries={self.retries!r} must be an integer >= 0")
        if self.address is not None:
            if self.backend != "ray":
                raise RunnerError(f"address={self.address!r} is for backend='ray' only")
            if not isinstance(self.address, str) or not self.address:
                raise RunnerError(f"address={self.address!r} must be 'auto' or a cluster address")
        if self.resume and self.records_path is None:
            raise RunnerError("resume=True needs a records_path to resume from")
        if self.sweep is not None and (not isinstance(self.sweep, str) or not self.sweep):
            raise RunnerError(f"sweep={self.sweep!r} must be a non-empty string or None")

    @property
    def in_process(self) -> bool:
        return self.backend == "local" and self.workers == 1 and not self.isolate


def strip_timings(value: Any) -> Any:
    """``value`` without the dict keys ending in ``_time_s``, at any depth."""
    if isinstance(value, Mapping):
        return {
            k: strip_timings(v)
            for k, v in value.items()
            if not (isinstance(k, str) and k.endswith(TIMING_SUFFIX))
        }
    if isinstance(value, list | tuple):
        return [strip_timings(v) for v in value]
    return value


@dataclass(frozen=True)
class JobRecord:
    """What a job produced: its worker's record, or the reason it failed.

    Attributes:
        job_id: the job's id.
        params_hash: :func:`params_hash` of the job's params.
        status: ``"ok"`` or ``"failed"``.
        attempts: how many times the job was started (> 1 after a worker died).
        record: the worker's record (``"ok"`` only).
        error: why it failed: the worker's traceback, or how its process died.
        wall_time_s: wall time of the last attempt in [s], as the runner measured it.
    """

    job_id: str
    params_hash: str
    status: str
    attempts: int
    record: dict[str, Any] | None = None
    error: str | None = None
    wall_time_s: float = math.nan

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def to_json(self) -> dict[str, Any]:
        return {
            "type": "record",
            "job_id": self.job_id,
            "params_hash": self.params_hash,
            "status": self.status,
            "attempts": self.attempts,
            "error": self.error,
            "wall_time_s": None if math.isnan(self.wall_time_s) else self.wall_time_s,
            "record": self.record,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> JobRecord:
        wall = data.get("wall_time_s")
        return cls(
            job_id=data["job_id"],
            params_hash=data["params_hash"],
            status=data["status"],
            attempts=int(data["attempts"]),
            record=data.get("record"),
            error=data.get("error"),
            wall_time_s=math.nan if wall is None else float(wall),
        )

    def comparable(self) -> dict[str, Any]:
        """The record without timings, for comparing runs (backends, worker counts, resumes)."""
        return strip_timings(
            {
                "job_id": self.job_id,
                "params_hash": self.params_hash,
                "status": self.status,
                "record": self.record,
            }  # fmt: skip
        )


@dataclass(frozen=True)
class RunSummary:
    """The outcome of :func:`robots.runner.run_jobs`.

    Attributes:
        records: one record per finished job, in the order of the jobs given (not completion).
        n_jobs: number of jobs asked for.
        n_resumed: records kept from the records file instead of being run again.
        records_path: the JSON-lines file, or None.
        backend: the backend used.
        workers: the number of workers.
        wall_time_s: the run's wall time in [s].
        dropped_torn_line: the records file ended in a torn line (from a crash), dropped.
    """

    records: list[JobRecord]
    n_jobs: int
    n_resumed: int = 0
    records_path: Path | None = None
    backend: str = "local"
    workers: int = 1
    wall_time_s: float = math.nan
    dropped_torn_line: bool = False

    @property
    def n_ok(self) -> int:
        return sum(r.ok for r in self.records)

    @property
    def n_failed(self) -> int:
        return sum(not r.ok for r in self.records)

    @property
    def complete(self) -> bool:
        """Every job has a record (ok or failed)."""
        return len(self.records) == self.n_jobs

    @property
    def failures(self) -> list[JobRecord]:
        return [r for r in self.records if not r.ok]

    def by_id(self) -> dict[str, JobRecord]:
        return {r.job_id: r for r in self.records}


def check_job_count(n: int, what: str) -> None:
    """Refuse a run of more than :data:`MAX_JOBS` jobs before any is built.

    Args:
        n: the number of jobs the run would have.
        what: how the count comes about, for the message (``"3 tasks x 2 planners x 10^9
            trials"``).

    Raises:
        RunnerError: ``n > MAX_JOBS``.
    """
    if n > MAX_JOBS:
        raise RunnerError(f"{what} = {n:,} jobs; one run takes at most {MAX_JOBS:,}")


def check_jobs(jobs: Sequence[Job]) -> list[Job]:
    """The jobs as a list, after checking their types and that their ids are unique."""
    jobs = list(jobs)
    check_job_count(len(jobs), "the job list")
    seen: set[str] = set()
    for job in jobs:
        if not isinstance(job, Job):
            raise RunnerError(f"jobs must be robots.runner.Job instances, got {type(job)}")
        if job.id in seen:
            raise RunnerError(f"duplicated job id {job.id!r}: ids must be unique in a sweep")
        seen.add(job.id)
    return jobs


def sweep_key(jobs: Sequence[Job]) -> str:
    """The default sweep identity: a hash of every job's id and params hash, in order."""
    text = canonical_json([[j.id, j.params_hash] for j in jobs])
    return "jobs-" + hashlib.sha256(text.encode()).hexdigest()[:16]
