"""A generic sweep runner: jobs on a local process pool or on Ray, streamed, resumable.

Nothing here knows of tasks or planners. An experiment builds a list of :class:`Job` (an id and
JSON params), a :class:`Worker` that loads what jobs share once per process and turns one job into
a JSON record, and calls :func:`run_jobs`. :class:`ResultSet` then writes its output files as one
set, swapped in at the end.

Example (a worker class at module level of an importable module)::

    class TrialWorker(Worker):
        def setup(self, context):              # once per process / Ray actor
            self.robot = robots.load()
        def run(self, job):                    # one JSON record per job
            return {"success": ..., "samples": ..., "plan_time_s": ...}

    out = ResultSet(args.out)                  # checks the folder before any work
    jobs = [Job(f"{t}/{p}/{i:03d}", {"task": t, "planner": p, "seed": i}) for ...]
    cfg = RunnerConfig(backend=args.backend, workers=args.workers, address=args.address,
                       records_path=out.records_path, resume=args.resume)
    summary = run_jobs(jobs, TrialWorker, cfg, context={"cache": str(cache)})
    out.write_text("trials.csv", table(summary.records))
    out.commit(report_text)                    # the report last, then the swap

:class:`RunInterrupted` (SIGINT/SIGTERM) carries what finished and an ``exit_code``.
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
from .jobs import (
    MAX_JOBS,
    Job,
    JobRecord,
    RunnerConfig,
    RunSummary,
    Worker,
    check_job_count,
    params_hash,
    strip_timings,
)
from .records import RecordsFile, read_records
from .results import ResultSet, check_output_dir
from .run import run_jobs

__all__ = [
    "Job",
    "MAX_JOBS",
    "check_job_count",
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
