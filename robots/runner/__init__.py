"""A generic sweep runner: jobs on a local process pool or on Ray, streamed, resumable.

Nothing here knows of tasks or planners. An experiment builds a list of :class:`Job` (an id and
JSON params), a :class:`Worker` that loads what jobs share once per process and turns one job into
a JSON record, and calls :func:`run_jobs`. :class:`ResultSet` then writes its output files as one
set, swapped in at the end.
"""

from .backends import import_ray
from .errors import (
    BackendUnavailableError,
    OutputDirError,
    RecordsMismatchError,
    RunInterrupted,
    RunnerError,
    WorkerSetupError,
)
from .jobs import Job, JobRecord, RunnerConfig, RunSummary, Worker, params_hash, strip_timings
from .records import RecordsFile, read_records
from .results import ResultSet, check_output_dir
from .run import run_jobs

__all__ = [
    "Job",
    "Worker",
    "RunnerConfig",
    "JobRecord",
    "RunSummary",
    "run_jobs",
    "params_hash",
    "strip_timings",
    "RecordsFile",
    "read_records",
    "ResultSet",
    "check_output_dir",
    "import_ray",
    "RunnerError",
    "RecordsMismatchError",
    "OutputDirError",
    "BackendUnavailableError",
    "WorkerSetupError",
    "RunInterrupted",
]
