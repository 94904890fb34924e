"""Where jobs run: in this process, in a local spawn process pool, or on Ray actors.

Each backend keeps ``workers`` workers, each running one job at a time, and reports what
happened to a job as an :class:`Event`: ``"ok"`` (a JSON text record), ``"error"`` (the worker
raised: its traceback) or ``"died"`` (its process or actor died). The runner decides on retries.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import pickle
import random
import signal
import sys
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import wait as mp_wait
from typing import Any

from .errors import BackendUnavailableError, RunnerError, WorkerSetupError
from .jobs import Job, RunnerConfig, Worker

WorkerFactory = Callable[[], Worker]


@dataclass
class Event:
    """What became of one submitted job."""

    job_id: str
    kind: str  # "ok" | "error" | "died"
    payload: str  # the record as JSON text, a traceback, or how the worker died
    wall_time_s: float


def _run_one(worker: Worker, job_json: dict) -> tuple[str, str, float]:
    """Run a job and time it [s]; the record comes back as JSON text, so that every backend
    yields equal values (tuples become lists, floats round-trip exactly)."""
    t0 = time.perf_counter()
    try:
        record = worker.run(Job.from_json(job_json))
        if not isinstance(record, dict):
            raise RunnerError(f"Worker.run must return a dict, got {type(record).__name__}")
        return "ok", json.dumps(record), time.perf_counter() - t0
    except Exception:
        return "error", traceback.format_exc(), time.perf_counter() - t0


def _exit_reason(exitcode: int | None) -> str:
    if exitcode is None:
        return "worker process died (exit status unknown)"
    if exitcode < 0:
        try:
            return f"worker process killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"worker process killed by signal {-exitcode}"
    return f"worker process exited with status {exitcode} while running the job"


class Backend:
    """The interface the runner drives (one job per worker at a time)."""

    workers: int
    interruptible = True  # may a signal handler raise inside wait()?

    def start(self, factory: WorkerFactory, context: Any) -> None:
        raise NotImplementedError

    def idle(self) -> int:
        """Number of workers without a job."""
        raise NotImplementedError

    def submit(self, job: Job) -> None:
        """Give a job to an idle worker."""
        raise NotImplementedError

    def wait(self) -> list[Event]:
        """Block until a submitted job has an event, and return the events; a backend that is not
        ``interruptible`` returns ``[]`` every fraction of a second, so that signals are seen."""
        raise NotImplementedError

    def close(self, force: bool = False) -> None:
        """Stop every worker; ``force`` kills them without waiting for their jobs."""
        raise NotImplementedError


# -- in this process ---------------------------------------------------------------------------


class InProcessBackend(Backend):
    """One worker in this process (``local``, 1 worker): no pool, no pickling, no isolation.

    Process-wide state that a worker commonly changes is restored on close: torch's thread count
    and default dtype, and the global ``random`` and legacy NumPy random states.
    """

    workers = 1

    def __init__(self):
        self._worker: Worker | None = None
        self._job: Job | None = None
        self._saved: dict[str, Any] = {}

    def start(self, factory, context):
        self._saved["random"] = random.getstate()
        np = sys.modules.get("numpy")
        if np is not None:
            self._saved["numpy"] = np.random.get_state()  # noqa: NPY002
        torch = sys.modules.get("torch")
        if torch is not None:
            self._saved["torch"] = (torch.get_num_threads(), torch.get_default_dtype())
        self._worker = factory()
        try:
            self._worker.setup(context)
        except Exception:
            raise WorkerSetupError(f"worker setup failed:\n{traceback.format_exc()}") from None

    def idle(self):
        return int(self._job is None)

    def submit(self, job):
        self._job = job

    def wait(self):
        job, self._job = self._job, None
        kind, payload, wall = _run_one(self._worker, job.to_json())
        return [Event(job.id, kind, payload, wall)]

    def close(self, force=False):
        try:
            if self._worker is not None:  # this process's resources: release them even on force
                self._worker.close()
        except Exception:
            if not force:
                raise
        finally:
            self._worker = None
            random.setstate(self._saved.get("random", random.getstate()))
            np = sys.modules.get("numpy")
            if "numpy" in self._saved and np is not None:
                np.random.set_state(self._saved["numpy"])  # noqa: NPY002
            torch = sys.modules.get("torch")
            if "torch" in self._saved and torch is not None:
                threads, dtype = self._saved["torch"]
                if torch.get_num_threads() != threads:
                    torch.set_num_threads(threads)
                torch.set_default_dtype(dtype)


# -- a local process pool --------------------------------------------------------------------


def _set_parent_death_signal(parent_pid: int) -> None:
    """Linux: the kernel sends SIGTERM to this process when its parent dies (even by SIGKILL)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)


def _pickled(factory, context, backend: str) -> tuple[bytes, bytes]:
    """The worker factory and context as bytes for our own worker processes or actors.

    Pickled here, not by multiprocessing or Ray, so that an unpicklable worker is a clear error
    before any process starts, and unpickling runs inside the worker's reported set-up. The
    bytes only ever travel from this process to the workers it starts; no file is unpickled.
    """
    try:
        return pickle.dumps(factory), pickle.dumps(context)
    except Exception as e:  # pickling raises PicklingError, TypeError, AttributeError, ...
        raise RunnerError(
            f"the worker factory and context must be picklable for {backend}: {e} "
            "(define the worker class at module level of an importable module)"
        ) from None


def _pool_worker_main(conn, factory_bytes: bytes, context_bytes: bytes, parent_pid: int) -> None:
    """A pool worker: set up once, then run jobs received on ``conn`` until ``None`` or EOF."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group; the parent decides
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _set_parent_death_signal(parent_pid)
    try:
        worker = pickle.loads(factory_bytes)()
        worker.setup(pickle.loads(context_bytes))
    except Exception:
        conn.send(("setup_error", None, traceback.format_exc(), 0.0))
        return
    conn.send(("ready", None, "", 0.0))
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            worker.close()
            return
        kind, payload, wall = _run_one(worker, msg)
        conn.send((kind, msg["id"], payload, wall))


class _Slot:
    def __init__(self, proc, conn):
        self.proc = proc
        self.conn = conn
        self.job: Job | None = None
        self.t0 = 0.0


class LocalPoolBackend(Backend):
    """``workers`` spawned processes, each fed one job at a time through its own pipe.

    Plain pipes (no queues, no semaphores) let the runner tell which job a dead worker held, and
    restart just that worker. Workers ignore SIGINT, die with their parent (``PR_SET_PDEATHSIG``
    on Linux), and are terminated, then killed, by :meth:`close`.
    """

    def __init__(self, workers: int):
        self.workers = workers
        self._ctx = mp.get_context("spawn")
        self._slots: list[_Slot] = []

    def start(self, factory, context):
        self._factory, self._context = _pickled(factory, context, "the local pool")
        self._slots = [self._spawn() for _ in range(self.workers)]

    def _spawn(self) -> _Slot:
        parent, child = self._ctx.Pipe(duplex=True)
        proc = self._ctx.Process(
            target=_pool_worker_main,
            args=(child, self._factory, self._context, os.getpid()),
            daemon=True,
            name="robots-runner-worker",
        )
        proc.start()
        child.close()
        return _Slot(proc, parent)

    def idle(self):
        return sum(s.job is None for s in self._slots)

    def submit(self, job):
        i, slot = next((i, s) for i, s in enumerate(self._slots) if s.job is None)
        if not slot.proc.is_alive():  # died while idle: replace it before giving it a job
            slot.proc.join()
            slot.conn.close()
            slot = self._slots[i] = self._spawn()
        slot.job, slot.t0 = job, time.perf_counter()
        try:
            slot.conn.send(job.to_json())
        except (BrokenPipeError, OSError):
            pass  # the worker is dead; wait() sees its sentinel and reports the job

    def wait(self):
        busy = [s for s in self._slots if s.job is not None]
        if not busy:
            raise RunnerError("wait() with no job submitted")
        handles = {}
        for s in busy:
            handles[s.conn] = s
            handles[s.proc.sentinel] = s
        ready = mp_wait(list(handles))
        events = []
        for slot in {id(handles[h]): handles[h] for h in ready}.values():
            event = self._collect(slot)
            if event is not None:
                events.append(event)
        return events

    def _collect(self, slot: _Slot) -> Event | None:
        msg = None
        try:
            if slot.conn.poll():
                msg = slot.conn.recv()
        except (EOFError, OSError):
            msg = None
        if msg is not None:
            kind, job_id, payload, wall = msg
            if kind == "ready":
                return None
            if kind == "setup_error":
                raise WorkerSetupError(f"worker setup failed:\n{payload}")
            job, slot.job = slot.job, None
            return Event(job.id, kind, payload, wall)
        if slot.proc.is_alive():
            return None  # woken by a message that was not complete yet
        slot.proc.join()
        reason = _exit_reason(slot.proc.exitcode)
        job = slot.job
        slot.conn.close()
        fresh = self._spawn()
        self._slots[self._slots.index(slot)] = fresh
        return Event(job.id, "died", reason, time.perf_counter() - slot.t0)

    def close(self, force=False):
        slots, self._slots = self._slots, []
        if not force:
            for s in slots:
                try:
                    s.conn.send(None)
                except (BrokenPipeError, OSError):
                    pass
            deadline = time.monotonic() + 10.0
            for s in slots:
                s.proc.join(max(0.0, deadline - time.monotonic()))
        for s in slots:
            if s.proc.is_alive():
                s.proc.terminate()
        deadline = time.monotonic() + 5.0
        for s in slots:
            s.proc.join(max(0.0, deadline - time.monotonic()))
            if s.proc.is_alive():
                s.proc.kill()
                s.proc.join()
            s.conn.close()
            s.proc.close()


# -- Ray ----------------------------------------------------------------------------------------


def import_ray():
    """Import Ray, or say how to install it."""
    try:
        import ray
    except ImportError:
        raise BackendUnavailableError(
            "backend='ray' needs Ray: install the [distributed] extra "
            "(pip install 'manifold-rrt[distributed]', or pip install ray)"
        ) from None
    return ray


def _numerics_variables() -> tuple[str, ...]:
    """The environment variables of the numerics policy (:mod:`torchmanifold.numerics`), which
    spawned pool workers inherit and Ray actors get through ``runtime_env``."""
    from torchmanifold.numerics import MODE_VARIABLE, PINNED

    return (*PINNED.variables(), MODE_VARIABLE)


class _RayWorkerActor:
    """A Ray actor holding one worker; set up once when the actor starts."""

    def __init__(self, factory_bytes: bytes, context_bytes: bytes):
        self._setup_error = None
        try:
            self._worker = pickle.loads(factory_bytes)()
            self._worker.setup(pickle.loads(context_bytes))
        except Exception:
            self._setup_error = traceback.format_exc()

    def run(self, job_json: dict) -> tuple[str, str, float]:
        if self._setup_error is not None:
            return "setup_error", self._setup_error, 0.0
        return _run_one(self._worker, job_json)

    def close(self) -> None:
        if self._setup_error is None:
            self._worker.close()


class RayBackend(Backend):
    """``workers`` Ray actors (1 CPU each), each running one job at a time.

    With ``address=None`` a local Ray instance with ``workers`` CPUs is started and shut down
    by :meth:`close`; with ``"auto"`` or a cluster address the runner connects to it (and only
    disconnects). If Ray is already initialised in this process, that session is used as is.
    A dead actor is replaced by a fresh one (which runs ``setup`` again).
    """

    interruptible = False  # an exception raised inside Ray's C++ wait becomes a SystemError

    def __init__(self, workers: int, address: str | None):
        self.workers = workers
        self.address = address
        self._ray = import_ray()
        self._owns_session = False
        self._actors: list[Any] = []
        self._inflight: dict[Any, tuple[int, Job, float]] = {}
        self.start_time_s = float("nan")

    def start(self, factory, context):
        ray = self._ray
        if getattr(factory, "__module__", None) == "__main__":
            raise RunnerError(
                f"the worker factory {getattr(factory, '__qualname__', factory)!r} is defined in "
                "__main__, which Ray actors cannot import: move it to an importable module"
            )
        t0 = time.perf_counter()
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": True}
            names = _numerics_variables()  # the actors compute in this process's numerics
            if self.address is None:
                kwargs["num_cpus"] = self.workers
                names = ("PYTHONPATH", "OMP_NUM_THREADS", *names)
            else:
                kwargs["address"] = self.address
            env = {k: os.environ[k] for k in names if k in os.environ}
            if env:
                kwargs["runtime_env"] = {"env_vars": env}
            ray.init(**kwargs)
            self._owns_session = True
        self._factory, self._context = _pickled(factory, context, "Ray")
        cpus = ray.cluster_resources().get("CPU", 0)
        if cpus < self.workers:
            warnings.warn(
                f"the Ray cluster has {cpus:g} CPUs for {self.workers} one-CPU actors: "
                "the extra actors wait for CPUs",
                stacklevel=4,
            )
        self._remote_cls = ray.remote(num_cpus=1, max_restarts=0)(_RayWorkerActor)
        self._actors = [self._new_actor() for _ in range(self.workers)]
        self._busy = [False] * self.workers
        self.start_time_s = time.perf_counter() - t0

    def _new_actor(self):
        return self._remote_cls.remote(self._factory, self._context)

    def idle(self):
        return self._busy.count(False)

    def submit(self, job):
        i = self._busy.index(False)
        self._busy[i] = True
        ref = self._actors[i].run.remote(job.to_json())
        self._inflight[ref] = (i, job, time.perf_counter())

    def wait(self):
        ray = self._ray
        ready, _ = ray.wait(list(self._inflight), num_returns=1, timeout=0.2)
        events = []
        for ref in ready:
            i, job, t0 = self._inflight.pop(ref)
            self._busy[i] = False
            wall = None
            try:
                kind, payload, wall = ray.get(ref)
            except ray.exceptions.RayActorError as e:
                ray.kill(self._actors[i], no_restart=True)
                self._actors[i] = self._new_actor()
                kind, payload = "died", f"Ray actor died while running the job: {e}"
            except ray.exceptions.RayError as e:
                kind, payload = "error", f"Ray error: {e}"
            if kind == "setup_error":
                raise WorkerSetupError(f"worker setup failed in a Ray actor:\n{payload}")
            wall = time.perf_counter() - t0 if wall is None else wall
            events.append(Event(job.id, kind, payload, wall))
        return events

    def close(self, force=False):
        ray = self._ray
        actors, self._actors = self._actors, []
        try:
            if not force and actors:
                try:
                    ray.get([a.close.remote() for a in actors], timeout=30)
                except Exception:  # noqa: BLE001  (closing is best effort)
                    pass
            for a in actors:
                ray.kill(a, no_restart=True)
        finally:
            self._inflight.clear()
            if self._owns_session:
                ray.shutdown()
                self._owns_session = False


def make_backend(config: RunnerConfig) -> Backend:
    """The backend that ``config`` names."""
    if config.backend == "ray":
        return RayBackend(config.workers, config.address)
    if config.in_process:
        return InProcessBackend()
    return LocalPoolBackend(config.workers)
