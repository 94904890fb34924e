"""The runner's errors: all derive from RunnerError, itself a RobotError."""

from __future__ import annotations

import signal
from typing import TYPE_CHECKING

from ..exceptions import RobotError

if TYPE_CHECKING:
    from .jobs import RunSummary


class RunnerError(RobotError):
    """Base class of the sweep runner's errors (bad jobs or config, unusable files, setup)."""


class RecordsMismatchError(RunnerError):
    """A records file to resume from belongs to a different sweep, or is damaged mid-file.

    Attributes:
        message: what is wrong, without advice.
        other_run: the file holds another sweep's records (a resume with other settings); the
            message then ends with the Python API's way out, which a command line replaces with
            its own (:attr:`message` stays without it).
    """

    def __init__(self, message: str, *, other_run: bool = False):
        self.message = message
        self.other_run = other_run
        hint = "; resume with that run's jobs, or pass resume=False to replace its records"
        super().__init__(message + (hint if other_run else ""))


class OutputDirError(RunnerError):
    """The output location is a file, a symlink, not writable, or in use by another run."""


class BackendUnavailableError(RunnerError, ImportError):
    """A backend's optional dependency is missing (Ray: install the [distributed] extra)."""


class WorkerSetupError(RunnerError):
    """A worker's ``setup(context)`` raised: every job would fail the same way."""


class RunInterrupted(RunnerError):
    """SIGINT or SIGTERM stopped a run; what finished is in ``summary`` and the records file.

    Attributes:
        signum: the signal received.
        summary: the records that finished before the signal.
        exit_code: the conventional exit status for the signal (128 + signum).
    """

    def __init__(self, signum: int, summary: RunSummary):
        self.signum = int(signum)
        self.summary = summary
        self.exit_code = 128 + self.signum
        name = signal.Signals(self.signum).name
        where = summary.records_path
        super().__init__(
            f"run interrupted by {name}: {len(summary.records)} of {summary.n_jobs} jobs recorded"
            + (f" in {where}; rerun with resume=True" if where else "")
        )
