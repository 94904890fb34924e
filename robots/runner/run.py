"""``run_jobs``: run a sweep's jobs on a backend, stream the records, resume, retry, interrupt."""

from __future__ import annotations

import contextlib
import json
import signal
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .backends import WorkerFactory, make_backend
from .errors import RunInterrupted
from .jobs import Job, JobRecord, RunnerConfig, RunSummary, check_jobs, sweep_key
from .records import RecordsFile


class _Interrupt(BaseException):
    def __init__(self, signum: int):
        self.signum = signum


class _Signals:
    """SIGINT/SIGTERM become an :class:`_Interrupt` raised in the main thread, except inside
    :meth:`critical` (a record being written), where it is raised when the section ends, and
    while ``defer`` is set (a backend whose waits must not be interrupted by an exception, Ray),
    where the run loop raises it between waits (:meth:`check`)."""

    def __init__(self):
        self.signum: int | None = None
        self.defer = False
        self._critical = False
        self._old: dict[int, Any] = {}

    def _handler(self, signum, frame):
        if self.signum is None:
            self.signum = signum
        if not (self._critical or self.defer):
            raise _Interrupt(signum)

    def check(self) -> None:
        if self.signum is not None:
            raise _Interrupt(self.signum)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handler)
        return self

    def reinstall(self) -> None:
        """Take the signals back from a library that set its own handlers (``ray.init`` installs
        a C-level SIGTERM handler that aborts the process)."""
        for s in self._old:
            signal.signal(s, self._handler)

    def __exit__(self, *exc):
        for s, old in self._old.items():
            signal.signal(s, old)

    @contextlib.contextmanager
    def critical(self) -> Iterator[None]:
        self._critical = True
        try:
            yield
        finally:
            self._critical = False
        self.check()


def _progress(config: RunnerConfig, total: int, initial: int):
    from tqdm.auto import tqdm

    return tqdm(
        total=total, initial=initial, desc="jobs", unit="job", disable=not config.progress,
        dynamic_ncols=True, smoothing=0.1,
    )  # fmt: skip


def run_jobs(
    jobs: Sequence[Job],
    worker_factory: WorkerFactory,
    config: RunnerConfig | None = None,
    context: Any = None,
) -> RunSummary:
    """Run every job on the configured backend, streaming each record as it arrives.

    Each worker is created once per process (or Ray actor) by ``worker_factory()`` and set up by
    ``setup(context)``; then it runs one job at a time. A job whose worker raised is recorded as
    failed with the traceback. A job whose worker process died is run again up to
    ``config.retries`` times (on a fresh worker), then recorded as failed with how it died.

    Args:
        jobs: the sweep's jobs (unique ids). Their order is the order of ``summary.records``.
        worker_factory: a zero-argument callable, usually a :class:`Worker` subclass, returning
            a worker. Pickled by reference for the pool and Ray: define it at module level.
        config: the backend, workers, records file, resume and retries (defaults: local, 1).
        context: given to every worker's ``setup``; picklable.

    Returns:
        The records of every job, in job order, and counts.

    Raises:
        RunInterrupted: SIGINT or SIGTERM arrived; the workers are stopped, what finished is in
            the records file and in the exception's ``summary``; exit with its ``exit_code``.
        RecordsMismatchError: ``resume=True`` with a records file of another sweep.
        WorkerSetupError: a worker's ``setup`` raised.
        BackendUnavailableError: ``backend="ray"`` without Ray installed.
    """
    config = config or RunnerConfig()
    t_start = time.perf_counter()
    jobs = check_jobs(jobs)
    sweep = config.sweep or sweep_key(jobs)
    backend = make_backend(config)  # before the records file: a missing Ray fails here
    store = None
    previous: dict[str, JobRecord] = {}
    if config.records_path is not None:
        store = RecordsFile.open(config.records_path, sweep=sweep, jobs=jobs, resume=config.resume)
        previous = {k: r for k, r in store.previous.items() if r.ok}
    done: dict[str, JobRecord] = dict(previous)
    todo = [j for j in jobs if j.id not in done]
    by_id = {j.id: j for j in jobs}
    interrupted: int | None = None
    bar = _progress(config, len(jobs), len(done))
    n_failed = 0
    bar.set_postfix(failed=n_failed, refresh=False)

    def summary() -> RunSummary:
        return RunSummary(
            records=[done[j.id] for j in jobs if j.id in done],
            n_jobs=len(jobs),
            n_resumed=len(previous),
            records_path=None if store is None else Path(store.path),
            backend=config.backend,
            workers=config.workers,
            wall_time_s=time.perf_counter() - t_start,
            dropped_torn_line=False if store is None else store.dropped_torn_line,
        )

    started = False
    clean = False
    with _Signals() as sig:
        try:
            if todo:
                started = True
                backend.start(worker_factory, context)
                sig.reinstall()
                sig.defer = not backend.interruptible
                pending: deque[tuple[Job, int]] = deque((j, 1) for j in todo)
                attempts: dict[str, int] = {}
                inflight = 0
                while pending or inflight:
                    while pending and backend.idle() > 0:
                        job, attempt = pending.popleft()
                        attempts[job.id] = attempt
                        backend.submit(job)
                        inflight += 1
                    for ev in backend.wait():
                        inflight -= 1
                        job, attempt = by_id[ev.job_id], attempts[ev.job_id]
                        if ev.kind == "died" and attempt <= config.retries:
                            pending.appendleft((job, attempt + 1))
                            continue
                        if ev.kind == "ok":
                            rec = JobRecord(job.id, job.params_hash, "ok", attempt,
                                            record=json.loads(ev.payload),
                                            wall_time_s=ev.wall_time_s)  # fmt: skip
                        else:
                            error = ev.payload
                            if ev.kind == "died":
                                error = f"{ev.payload} (attempt {attempt} of {config.retries + 1})"
                            rec = JobRecord(job.id, job.params_hash, "failed", attempt,
                                            error=error, wall_time_s=ev.wall_time_s)  # fmt: skip
                            n_failed += 1
                        with sig.critical():
                            if store is not None:
                                store.append(rec)
                            done[job.id] = rec
                            bar.set_postfix(failed=n_failed, refresh=False)
                            bar.update(1)
                    sig.check()  # a deferred signal (Ray), once the finished jobs are recorded
            clean = True
        except _Interrupt as e:
            interrupted = e.signum
        finally:
            sig.defer = True  # a second Ctrl-C must not cut the clean-up short
            try:
                if started:
                    backend.close(force=not clean)
            finally:
                bar.close()
                if store is not None:
                    store.close()
        if interrupted is None and sig.signum is not None:  # arrived while closing
            interrupted = sig.signum
    if interrupted is not None:
        raise RunInterrupted(interrupted, summary())
    return summary()
