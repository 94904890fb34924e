"""The viewer: a local web page (viser) that plays executed motions, draws the planning tree in
the manifold's chart, and plans a new motion when the target is dragged and released."""

from __future__ import annotations

import contextlib
import io
import math
import queue
import socket
import threading
import time
from concurrent.futures import Future

import mujoco
import numpy as np
import torch

from ..exceptions import RobotError, ViewerError
from ..registry import registry
from ..sim import Robot, RolloutConfig, RolloutEvaluator, execute, execute_trajectory
from ..sim.support import Support
from . import files
from .config import PLANNER_NAMES, ReleaseOutcome, ViewerConfig
from .geoms import RobotGeoms
from .tree import ChartView, RecordingEvaluator

CAMERA_POSITION = (0.27, -0.78, 0.36)
CAMERA_LOOK_AT = (0.27, 0.0, 0.15)
CHART_POSITION = (0.52, 0.0, 0.2)
CHART_WXYZ = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)
"""The chart's plane is the world's x-z plane beside the robot, facing the camera (-y)."""
JOIN_TIMEOUT_S = 10.0
"""How long :meth:`Viewer.stop` waits for a job in progress (a plan is cancelled at once)."""


def _import_viser():
    try:
        import viser
    except ModuleNotFoundError:
        raise ViewerError(
            "the viewer needs viser: pip install 'manifold-rrt[viewer]' (scripts/bootstrap.sh "
            "installs it)"
        ) from None
    return viser


def check_port_free(host: str, port: int) -> None:
    """Raise :class:`ViewerError` if ``port`` cannot be bound on ``host`` (0: always free)."""
    if port == 0:
        return
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as e:
        raise ViewerError(f"host {host!r} is not an address of this machine ({e})") from None
    fam, _, _, _, addr = infos[0]
    with socket.socket(fam, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the server binds
        try:
            s.bind(addr)
        except OSError as e:
            raise ViewerError(
                f"port {port} on {host} is in use ({e.strerror}); pass another --port, or 0 "
                "for any free one"
            ) from None


class _Cancelled(Exception):
    pass


class _CancellableEvaluator(RecordingEvaluator):
    """A recording evaluator that refuses every expansion once the viewer stops, so that a
    planner in progress runs out of its iterations at once."""

    def __init__(self, evaluator, stopping: threading.Event) -> None:
        super().__init__(evaluator)
        self._stopping = stopping

    def evaluate(self, q_from, q_to):
        if self._stopping.is_set():
            raise _Cancelled("the viewer stopped")
        return super().evaluate(q_from, q_to)


class Motion:
    """An executed motion as the page plays it.

    Attributes:
        label: what it is (a plan, a file, a demonstration).
        result: the :class:`robots.ExecutionResult` (its ``qpos`` are the physics' states).
        time: (S + 1,) time of each state [s].
        poses: (S + 1, nbody, 7) body poses of each state (mj_forward).
        path: (T, dim) the executed vertices [rad].
        vertex_times: (T,) when each vertex is commanded [s].
        target: (3,) the swing-sole target of the foot error [m], or None.
    """

    def __init__(self, label: str, result, geoms: RobotGeoms, target=None) -> None:
        self.label, self.result = label, result
        traj = result.trajectory
        self.time = np.asarray(traj.time, dtype=float)
        self.poses = geoms.poses(result.qpos)
        self.path = np.asarray(traj.path, dtype=float)
        self.vertex_times = np.asarray(traj.vertex_times, dtype=float)
        self.target = None if target is None else np.asarray(target, dtype=float)

    @property
    def duration(self) -> float:
        return float(self.time[-1])

    @property
    def valid(self) -> bool:
        """The motion passes every check."""
        return bool(self.result.valid)

    @property
    def dt(self) -> float:
        """The time between states [s]."""
        return float(self.result.trajectory.dt)

    @property
    def start_qpos(self) -> np.ndarray:
        """(nq,) the model's position at the start."""
        return self.result.qpos[0]

    @property
    def end_qpos(self) -> np.ndarray:
        """(nq,) the model's position at the end."""
        return self.result.end_qpos

    def index(self, t: float) -> int:
        """The state at time t [s] (the last one at or before it)."""
        return int(np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, len(self.time) - 1))

    def vertex(self, t: float) -> int:
        """The path vertex nearest in commanded time to t [s]."""
        return int(np.argmin(np.abs(self.vertex_times - t)))

    def verdict(self) -> str:
        """Markdown: the verdict, the first failing segment and the physical foot error."""
        r = self.result
        n = r.trajectory.n_segments
        lines = [f"**{self.label}**", ""]
        if r.valid:
            lines.append("Verdict: **executes** (every check passes)")
        else:
            lines.append(f"Verdict: **fails: {r.reason}**")
            if r.failed_segment is not None:
                lines.append(
                    f"First failing segment: **{r.failed_segment}** of {n} "
                    f"(vertex {r.failed_segment} -> {r.failed_segment + 1}), by t = "
                    f"{r.failed_time:.2f} s"
                )
        err = r.task_error_mm
        lines.append(
            "Physical foot error: " + ("n/a (no target)" if err is None else f"**{err:.1f} mm**")
        )
        lines.append(
            f"End support: {r.end_support}; max tilt {r.max_tilt_deg:.1f} deg; "
            f"{n} segments, {self.duration:.2f} s"
        )
        return "  \n".join(lines)


class RecordedMotion(Motion):
    """A fixed-base robot's executed motion as the page plays it: what its driver's
    ``execute_motion`` returns.

    Attributes:
        label: what it is.
        result: the driver's execution record (``executable``, ``exec_reason``,
            ``exec_failed_segment``, ``task_error_mm``, and the robot's own fields such as
            ``tracking_error_rad`` and ``exec_violation``).
        time, poses, path, vertex_times, target: as :class:`Motion` (the target in the world
            frame).
        q: (S + 1, dim) the planned joints' angles in each state [rad].
        task_frame: what the target is the position of (the driver's ``task_frame``).
    """

    def __init__(self, label: str, record: dict, states: dict, path, geoms: RobotGeoms,
                 target=None, task_frame: str = "the task frame") -> None:  # fmt: skip
        self.label, self.result, self.task_frame = label, record, task_frame
        self.time = np.asarray(states["time"], dtype=float)
        self._qpos = np.asarray(states["qpos"], dtype=float)
        self.q = np.asarray(states["q"], dtype=float)
        self.poses = geoms.poses(self._qpos)
        self.path = np.asarray(path, dtype=float)
        self.vertex_times = np.asarray(states["vertex_times"], dtype=float)
        self._dt = float(states["dt"])
        self.target = None if target is None else np.asarray(target, dtype=float)

    @property
    def valid(self) -> bool:
        return bool(self.result["executable"])

    @property
    def dt(self) -> float:
        return self._dt

    @property
    def start_qpos(self) -> np.ndarray:
        return self._qpos[0]

    @property
    def end_qpos(self) -> np.ndarray:
        return self._qpos[-1]

    def verdict(self) -> str:
        """Markdown: the verdict, the first failing segment, the task-space error, the servo
        tracking error and the task's known constraint along the executed motion."""
        r, n = self.result, len(self.path) - 1
        lines = [f"**{self.label}**", ""]
        if self.valid:
            lines.append("Verdict: **executes** (every check passes)")
        else:
            lines.append(f"Verdict: **fails: {r['exec_reason']}**")
            seg = r.get("exec_failed_segment")
            if seg is not None:
                lines.append(f"First failing segment: **{seg}** of {n}")
        err = r.get("task_error_mm")
        lines.append("Task-space error: " + ("n/a (no target)" if err is None else
                     f"**{err:.1f} mm** ({self.task_frame})"))  # fmt: skip
        if r.get("tracking_error_rad") is not None:
            lines.append(f"Largest servo tracking error: {r['tracking_error_rad']:.4f} rad")
        for k, v in (r.get("exec_violation") or {}).items():
            lines.append(f"Known constraint along the motion: {k} max **{v['max']:.3g}**, "
                         f"mean {v['mean']:.3g}")  # fmt: skip
        lines.append(f"{n} segments, {self.duration:.2f} s")
        return "  \n".join(lines)


class _Worker:
    """One daemon thread that runs the viewer's jobs in order (load, plan, open)."""

    def __init__(self, lock: threading.Lock) -> None:
        self._lock = lock
        self._q: queue.Queue = queue.Queue()
        self.busy = threading.Event()
        self.thread = threading.Thread(target=self._run, name="mrrt-view-worker", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while True:
            item = self._q.get()
            if item is None:
                return
            fut, fn, args = item
            if not fut.set_running_or_notify_cancel():
                continue
            self.busy.set()
            try:
                with self._lock:
                    fut.set_result(fn(*args))
            except BaseException as e:  # noqa: BLE001  (handed to the caller)
                fut.set_exception(e)
            finally:
                self.busy.clear()

    def pending(self) -> bool:
        return not self._q.empty() or self.busy.is_set()

    def submit(self, fn, *args) -> Future:
        fut: Future = Future()
        self._q.put((fut, fn, args))
        return fut

    def stop(self, timeout: float) -> bool:
        self._q.put(None)
        self.thread.join(timeout)
        return not self.thread.is_alive()


class Viewer:
    """A local web page that shows a task's robot, plays executed motions from the physics,
    draws the planning tree in the learned manifold's chart and plans on a target release.

    The page (viser) shows: the robot drawn from its MJCF geoms; the current motion with
    play/pause, a timeline scrubber and a speed slider, its verdict, first failing segment
    and physical foot error; the chart with the demonstrations, the tree, the path, the
    invalid samples by reason and the path vertex under the scrubber; a draggable target at
    the swing foot. Releasing the target solves the task-space goal on the manifold
    (:func:`robots.solve_task_goal`), plans with the chosen planner and seed
    (:func:`robots.experiments.run_trial`), executes the path (:func:`robots.execute`) and
    shows it; "unreachable" and "unstable" goals are shown as such.

    The robot is the task's (:mod:`robots.registry`). A fixed-base robot (its driver's
    ``fixed_base``) is shown through its driver: the target is its task frame in the world
    frame (the driver's ``task_frame``), a release solves the goal configuration by the
    driver's ``solve_target`` from the demonstrations (as ``mrrt plan --target``), and every
    motion is the driver's ``execute_motion``, its verdict with the task-space error and the
    task's known constraint along it; the driver's ``camera`` and ``viewer_chart`` frame the
    page. Loading a task of another robot switches the page to that robot.

    Every action of the page is a method here (:meth:`open_path`, :meth:`set_time`,
    :meth:`release_target`, :meth:`play`, :meth:`pause`), so tests and notebooks can drive it.
    Work runs on one worker thread; :meth:`stop` ends it, the playback thread and the server.

    Args:
        task: a shipped task's name ("step"), a demonstration file or a ``Task``; None: none
            yet (:meth:`load` one).
        config: the settings (default ``ViewerConfig()``).
        robot: the task's robot, loaded (default: its driver loads it; without a task, the
            registry's default robot).
        wait: load the task in this thread before returning (its manifold trained or read
            from the cache); False: on the worker thread, while the page already answers.

    Raises:
        ViewerError: viser is missing, the port is in use, or a bad setting.
        RobotError: a bad task (before the server starts).
    """

    def __init__(self, task=None, config: ViewerConfig | None = None, *,
                 robot: Robot | None = None, wait: bool = True) -> None:  # fmt: skip
        from ..demonstrations import as_task

        cfg = config or ViewerConfig()
        if not isinstance(cfg, ViewerConfig):
            raise ViewerError(f"config must be a ViewerConfig; got {type(cfg).__name__}")
        self.config = cfg
        if task is not None:
            as_task(task)  # a bad task fails here, before any work
        viser = _import_viser()
        check_port_free(cfg.host, cfg.port)
        self.driver = _driver_of(task, robot)
        if robot is None:
            robot = self.driver.load()
        self.robot = robot
        self._stopping = threading.Event()
        self._lock = threading.RLock()  # the motion, the time and the scene's playback state
        self._stopped = False
        self.motion: Motion | None = None
        self.outcome: ReleaseOutcome | None = None
        self.opened: files.Opened | None = None
        self.setup = self.model = self.chart = None
        self._t = 0.0
        self._playing = False
        self._speed = float(cfg.speed)
        self._evaluator = self._make_evaluator(None)
        self._evaluator_task: str | None = None
        with contextlib.redirect_stdout(io.StringIO()):  # viser's banner: we print our URL
            self.server = viser.ViserServer(host=cfg.host, port=cfg.port, verbose=False)
        try:
            self.port = int(self.server.get_port())
            if cfg.port and self.port != cfg.port:
                raise ViewerError(f"port {cfg.port} on {cfg.host} was taken while starting")
            self._build_page()
        except BaseException:
            self._close_server()
            self._evaluator.close()
            raise
        self._job_lock = threading.Lock()  # one job at a time: a load, a plan or a file
        self._loading: Future = Future()
        self._worker = _Worker(self._job_lock)
        self._player = threading.Thread(target=self._play_loop, name="mrrt-view-play",
                                        daemon=True)  # fmt: skip
        self._player.start()
        if task is not None and wait:
            self.load(task)
        elif task is not None:
            self._loading = self._worker.submit(self._load, task)

    @property
    def fixed_base(self) -> bool:
        """The robot is bolted down: the target is its task frame in the world frame."""
        return bool(self.driver.fixed_base)

    def _make_evaluator(self, task: str | None):
        """The evaluator of the robot's ``task`` (None: before a task): a floating base's
        rollout evaluator (one thread), or the driver's evaluator of the task."""
        if not self.fixed_base:
            return RolloutEvaluator(self.robot, RolloutConfig(nthread=1))
        return self.driver.evaluator(self.robot, task or "", None)

    # ------------------------------------------------------------------ life cycle

    @property
    def url(self) -> str:
        """The page's address."""
        host = self.config.host
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port}/"

    def load(self, task) -> None:
        """Load a task in this thread (Ctrl-C interrupts a training): train its manifold or
        read it from the cache, build the chart, and show its first demonstration executed.

        Raises:
            RobotError: a bad task or demonstration file.
        """
        self._check_running()
        with self._job_lock:
            fut: Future = Future()
            self._loading = fut
            try:
                fut.set_result(self._load(task))
            except BaseException as e:
                fut.set_exception(e)
                raise

    def wait_ready(self, timeout: float | None = None) -> None:
        """Block until the task is loaded; re-raise what loading raised.

        Raises:
            ViewerError: no task was given.
        """
        if self.setup is None and not self._loading.running() and not self._loading.done():
            if not self._worker.pending():
                raise ViewerError("no task is loaded: give one, or call load(task)")
        self._loading.result(timeout)

    @property
    def ready(self) -> bool:
        return self._loading.done() and self._loading.exception() is None

    def stop(self) -> None:
        """Stop the playback, the work in progress (a plan is cancelled) and the server; close
        the evaluator. Idempotent."""
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
        self._stopping.set()
        self._player.join(JOIN_TIMEOUT_S)
        done = self._worker.stop(JOIN_TIMEOUT_S)
        self._close_server()
        if done:
            self._evaluator.close()

    def _close_server(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            if not self._stopped:
                self.stop()

    def _check_running(self) -> None:
        if self._stopped:
            raise ViewerError("the viewer is stopped")

    # ------------------------------------------------------------------ the page

    def _build_page(self) -> None:
        s, g = self.server, self.server.gui
        s.scene.set_up_direction("+z")
        s.initial_camera.position, s.initial_camera.look_at = self._camera()
        s.scene.add_light_directional("/sun", intensity=1.5, position=(1, -2, 3))
        self.geoms = RobotGeoms(s.scene, self.robot)
        self.target = s.scene.add_transform_controls(
            "/target", scale=0.12, disable_rotations=True, depth_test=False, visible=False
        )
        self._target_label = s.scene.add_label("/target/label", "", position=(0, 0, 0.03))
        self.reached = s.scene.add_icosphere("/reached", radius=0.007, color=(44, 160, 44),
                                             visible=False)  # fmt: skip
        self._title = g.add_markdown("### mrrt view")
        self._status = g.add_markdown("Loading the task...")
        with g.add_folder("Motion"):
            self._play_button = g.add_button("Play")
            self._time = g.add_slider("time [s]", 0.0, 1.0, 0.005, 0.0)
            self._speed_slider = g.add_slider("speed", 0.05, 2.0, 0.05, self._speed)
            self._verdict = g.add_markdown("")
        with g.add_folder("Target and planner"):
            self._target_help = g.add_markdown(self._target_text())
            self._planner = g.add_dropdown("planner", PLANNER_NAMES,
                                           initial_value=self.config.planner)
            self._seed = g.add_number("seed", self.config.seed, min=0, step=1)
            self._release = g.add_markdown("")
        with g.add_folder("Chart"):
            self._legend = g.add_html("")
        with g.add_folder("Open a file"):
            self._file = g.add_text("path", "")
            self._open_button = g.add_button("Open")
            self._records = g.add_dropdown("record", ("-",), initial_value="-", visible=False)

        @self._play_button.on_click
        def _(_) -> None:
            self.pause() if self._playing else self.play()

        @self._time.on_update
        def _(e) -> None:
            if e.client is not None:  # a user's scrub (the server's own sets come back too)
                self.pause()
                self.set_time(self._time.value)

        @self._speed_slider.on_update
        def _(e) -> None:
            self._speed = float(self._speed_slider.value)

        @self.target.on_update
        def _(e) -> None:
            if e.phase == "end" and e.client is not None:
                self._worker.submit(self._release_job, self._target_from_world(), True)

        @self._open_button.on_click
        def _(_) -> None:
            self._worker.submit(self._open_job, self._file.value, None, True)

        @self._records.on_update
        def _(e) -> None:
            if e.client is not None and self.opened is not None and self._records.value != "-":
                i = int(self._records.value.split(":")[0])
                self._worker.submit(self._open_job, None, i, True)

    def _say(self, text: str) -> None:
        self._status.content = text

    def _camera(self) -> tuple[tuple, tuple]:
        """(position, look-at) of the page's camera [m]: the driver's ``camera`` framing
        (MuJoCo's free-camera look-at, distance, azimuth, elevation) where it has one."""
        cam = getattr(self.driver, "camera", None)
        if cam is None:
            return CAMERA_POSITION, CAMERA_LOOK_AT
        look, dist, az, el = cam
        a, e = math.radians(az), math.radians(el)
        ahead = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        pos = np.asarray(look, dtype=float) - dist * ahead
        return tuple(float(v) for v in pos), tuple(float(v) for v in look)

    def _chart_layout(self) -> tuple[tuple, float]:
        """(centre (3,) [m], the demonstrations' extent [m]) of the chart drawing."""
        layout = getattr(self.driver, "viewer_chart", None)
        pos, size = (CHART_POSITION, 0.3) if layout is None else layout
        return pos, size if self.config.chart_size is None else self.config.chart_size

    def _target_text(self) -> str:
        if not self.fixed_base:
            return "Drag the gizmo at the swing foot and release it to plan there."
        return (f"Drag the gizmo ({self.driver.task_frame}) and release it to plan there: its "
                "configuration is solved by the robot's inverse kinematics.")  # fmt: skip

    def _use_robot(self, drv) -> None:
        """Show the robot of ``drv`` (a task of another robot was loaded): its model, its
        geoms, the camera framing it."""
        if drv.name == self.driver.name:
            return
        robot = drv.load()
        with self._lock:
            for h in self.geoms.bodies:
                h.remove()
            self.driver, self.robot = drv, robot
            self.geoms = RobotGeoms(self.server.scene, robot)
            self.motion = None
            self.reached.visible = self.target.visible = False
            self._evaluator.close()
            self._evaluator, self._evaluator_task = self._make_evaluator(None), None
            self._target_help.content = self._target_text()
            pos, look = self._camera()
            self.server.initial_camera.position, self.server.initial_camera.look_at = pos, look
            for c in self.server.get_clients().values():
                c.camera.position, c.camera.look_at = pos, look

    # ------------------------------------------------------------------ loading

    def _load(self, task) -> None:
        import torchmanifold
        from torchmanifold import Chart

        from ..demonstrations import as_task
        from ..experiments.trial import prepare_task, swing_position
        from ..sim import Kinematics

        t = as_task(task)
        self._use_robot(registry().driver(t.robot))
        self._say(f"Loading **{t.name}**: its manifold from the cache in "
                  f"{self.config.cache_dir}, or training it...")  # fmt: skip
        setup = prepare_task(t, self.config.cache_dir, lsml=self.config.lsml, robot=self.robot)
        if self.fixed_base and self._evaluator_task != t.name:  # its allowed contacts
            self._evaluator.close()
            self._evaluator, self._evaluator_task = self._make_evaluator(t.name), t.name
        model = torchmanifold.load(setup.checkpoint)
        sel = setup.trajectories or range(len(t.demonstrations.trajectories))
        trajs = [np.asarray(t.demonstrations.trajectories[i], dtype=float) for i in sel]
        chart = Chart(model, [torch.tensor(q) for q in trajs])
        with self._lock:
            if self.chart is not None:
                self.chart.frame.remove()
            self.task, self.setup, self.model, self._models = t, setup, model, {}
            self.chart_trajectories = trajs
            self._models[setup.checkpoint] = model
            self.kinematics = None if self.fixed_base else Kinematics(self.robot)
            pos, size = self._chart_layout()
            self.chart = ChartView(self.server.scene, chart, trajs, "/chart", pos, CHART_WXYZ,
                                   size)  # fmt: skip
        if self.fixed_base:
            self._load_fixed(t, setup, model, trajs)
            return
        self._title.content = (
            f"### mrrt view: {t.name}\nmanifold d = {model.manifold_dim}, "
            f"{'cached' if setup.training.get('cached') else 'trained'}; stance foot "
            f"{setup.stance}, ends in {setup.end_support or 'any'} support"
        )
        goal_foot = swing_position(self.robot, setup.goal, setup.stance)
        res = execute(self.robot, trajs[0], self.config.execution, self._evaluator,
                      target=goal_foot, stance=setup.stance,
                      end_support=setup.end_support)  # fmt: skip
        self._show(Motion(f"{t.name}: the original demonstration, executed", res, self.geoms,
                          goal_foot), trajs[0], None, {})  # fmt: skip
        self._place_target(goal_foot)
        self._say(f"Ready: **{t.name}**. Play the demonstration, or drag the target.")

    def _load_fixed(self, t, setup, model, trajs) -> None:
        """A fixed-base robot's task: its first demonstration executed by its driver, the
        target at the task frame of the setup's goal (world frame)."""
        drv = self.driver
        self._title.content = (
            f"### mrrt view: {t.name}\nmanifold d = {model.manifold_dim}, "
            f"{'cached' if setup.training.get('cached') else 'trained'}; robot {drv.name} "
            f"(fixed base)" + (f", query {setup.query}" if setup.query else "")
        )
        goal = np.asarray(drv.task_point(self.robot, setup.goal, None), dtype=float)
        self._show(self._execute_fixed(f"{t.name}: the original demonstration, executed",
                                       trajs[0], None), trajs[0], None, {})  # fmt: skip
        self._place_target(goal)
        self._say(f"Ready: **{t.name}**. Play the demonstration, or drag the target.")

    def _execute_fixed(self, label: str, path, target) -> RecordedMotion:
        """Execute a (T, dim) path through the driver (target (3,) in the world frame [m];
        None: where the path's last vertex puts the task frame)."""
        drv, path = self.driver, np.asarray(path, dtype=float)
        if target is None:
            target = drv.task_point(self.robot, path[-1], None)
        rec, states = drv.execute_motion(self.robot, self._evaluator, path,
                                         self.config.execution, task=self.setup.task,
                                         target=np.asarray(target, dtype=float))  # fmt: skip
        return RecordedMotion(label, rec, states, path, self.geoms, target, drv.task_frame)

    # ------------------------------------------------------------------ showing

    def _stance_frame(self, qpos0: np.ndarray) -> tuple[np.ndarray, float]:
        """Origin (3,) and heading [rad] of the stance sole in a motion's first state (a
        fixed-base robot: the world frame)."""
        if self.fixed_base:
            return np.zeros(3), 0.0
        m = self.robot.model
        d = mujoco.MjData(m)
        d.qpos[:] = qpos0
        mujoco.mj_kinematics(m, d)
        sid = self.robot.sites[Support.side(self.setup.stance)]
        r = d.site_xmat[sid].reshape(3, 3)
        return d.site_xpos[sid].copy(), math.atan2(r[1, 0], r[0, 0])

    def _to_world(self, rel: np.ndarray) -> np.ndarray:
        o, psi = self._frame
        c, s = math.cos(psi), math.sin(psi)
        return o + np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1], rel[2]])

    def _target_from_world(self) -> np.ndarray:
        o, psi = self._frame
        d = np.asarray(self.target.position, dtype=float) - o
        c, s = math.cos(psi), math.sin(psi)
        return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])

    def _place_target(self, rel) -> None:
        self.target.position = self._to_world(np.asarray(rel, dtype=float))
        self.target.visible = True

    def _show(self, motion: Motion, path, expansions, extra: dict) -> None:
        """Make ``motion`` the page's motion, its path (and tree) the chart's, at t = 0."""
        with self._lock:
            legend = self.chart.show(np.asarray(path, dtype=float), expansions)
            self.motion = motion
            self._frame = self._stance_frame(motion.start_qpos)
            self._t = 0.0
            self._time.max = max(motion.duration, 1e-3)
            self._time.step = motion.dt
            self._verdict.content = motion.verdict()
            self._legend.content = _legend_html(legend, expansions, extra)
            self.reached.position = self._reached(motion)
            self.reached.color = (44, 160, 44) if motion.valid else (214, 39, 40)
            self.reached.visible = True
            self._draw(0.0)
        self.server.flush()

    def _reached(self, motion: Motion) -> np.ndarray:
        """(3,) where the motion's end puts the task frame (the swing sole), world frame [m]."""
        if self.fixed_base:
            return np.asarray(self.driver.task_point(self.robot, motion.q[-1], None), float)
        swing = self.robot.sites[Support.side(self.setup.stance).other]
        return _site_pos(self.robot, motion.end_qpos, swing)

    def _draw(self, t: float) -> None:
        m = self.motion
        with self.server.atomic():
            self.geoms.show(m.poses[m.index(t)])
            self.chart.highlight_vertex(m.vertex(t))
            self._time.value = float(min(t, m.duration))

    # ------------------------------------------------------------------ playback

    def play(self) -> None:
        """Play the motion from the current time (looping)."""
        self._check_running()
        self._playing = True
        self._play_button.label = "Pause"

    def pause(self) -> None:
        self._playing = False
        self._play_button.label = "Play"

    @property
    def time(self) -> float:
        """The timeline position [s]."""
        return self._t

    @property
    def speed(self) -> float:
        return self._speed

    @speed.setter
    def speed(self, v: float) -> None:
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0.05 <= v <= 10:
            raise ViewerError(f"speed must be a number in [0.05, 10]; got {v!r}")
        self._speed = float(v)
        self._speed_slider.value = min(float(v), self._speed_slider.max)

    def set_time(self, t: float) -> None:
        """Show the motion's state at time t [s] (clipped to the motion) and the path vertex
        commanded nearest to it."""
        self._check_running()
        if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
            raise ViewerError(f"time must be a finite number [s]; got {t!r}")
        with self._lock:
            if self.motion is None:
                raise ViewerError("no motion is loaded yet")
            self._t = float(np.clip(t, 0.0, self.motion.duration))
            self._draw(self._t)
        self.server.flush()

    def _play_loop(self) -> None:
        period = 1.0 / self.config.fps
        last = time.perf_counter()
        while not self._stopping.wait(period):
            now = time.perf_counter()
            dt, last = now - last, now
            with self._lock:
                if not self._playing or self.motion is None:
                    continue
                t = self._t + dt * self._speed
                self._t = 0.0 if t > self.motion.duration else t
                self._draw(self._t)

    # ------------------------------------------------------------------ target release

    def release_target(self, target, *, wait: bool = True) -> ReleaseOutcome | Future:
        """Release the target at a swing-sole position: solve the goal on the manifold, plan
        with the page's planner and seed, execute, and show the result.

        Args:
            target: (3,) the swing sole's centre in the stance sole's frame [m] (as ``mrrt
                plan --target``); the gizmo moves there.
            wait: block for the outcome; False: return a ``Future`` of it.

        Returns:
            The :class:`ReleaseOutcome` (or its ``Future``).

        Raises:
            ViewerError: a target that is not 3 finite numbers, or a stopped viewer.
        """
        self._check_running()
        x = np.asarray(target, dtype=float)
        if x.shape != (3,) or not np.isfinite(x).all():
            raise ViewerError(f"target must be 3 finite numbers x, y, z [m]; got {target!r}")
        self.wait_ready()
        self._place_target(x)
        fut = self._worker.submit(self._release_job, x, False)
        return fut.result() if wait else fut

    def _release_job(self, x: np.ndarray, from_page: bool) -> ReleaseOutcome | None:
        from ..experiments.trial import run_trial
        from ..task_goals import solve_task_goal

        t0 = time.perf_counter()
        if self.setup is None:
            return self._report(ReleaseOutcome(x, "error", "error: no task is loaded"), from_page)
        planner, seed = str(self._planner.value), int(self._seed.value)
        setup = self.setup
        xs = ", ".join(f"{v * 1e3:.0f}" for v in x)
        self._release.content = f"Target ({xs}) mm: solving the goal..."
        out = ReleaseOutcome(target=x, status="error", message="")
        if self.fixed_base:
            return self._release_fixed(out, planner, seed, xs, t0, from_page)
        try:
            goal = solve_task_goal(
                self.robot, self.model, x, stance=setup.stance, end_support=setup.end_support,
                evaluator=self._evaluator, config=self.config.goal_config(),
                kinematics=self.kinematics,
            )  # fmt: skip
            out.goal, out.solve_s = goal, time.perf_counter() - t0
            if not goal.success:
                out.status = goal.status
                out.message = (goal.message if goal.message.startswith(goal.status)
                               else f"{goal.status}: {goal.message}")  # fmt: skip
                return self._report(out, from_page)
            self._release.content = f"Target ({xs}) mm: planning with {planner}, seed {seed}..."
            rec_ev = _CancellableEvaluator(self._evaluator, self._stopping)
            t1 = time.perf_counter()
            rec = run_trial(setup, planner, seed, self.config.settings, robot=self.robot,
                            evaluator=rec_ev, models=self._models,
                            goal=goal.q.tolist())  # fmt: skip
            out.record, out.plan_s = rec, time.perf_counter() - t1
            if self._stopping.is_set():
                out.message = "cancelled: the viewer stopped"
                return out
            path = np.asarray(rec["path"], dtype=float)
            label = f"{planner}, seed {seed}, to ({xs}) mm"
            if not rec["success"]:
                out.status = "no path"
                out.message = f"no path: {rec['stop_reason']}"
                with self._lock:
                    self.pause()
                    exp = rec_ev.expansions()
                    legend = self.chart.show(path, exp)
                    self._legend.content = _legend_html(legend, exp, {"metrics": rec})
                    self._verdict.content = f"**no path** to ({xs}) mm: {rec['stop_reason']}"
                return self._report(out, from_page)
            t2 = time.perf_counter()
            res = execute(self.robot, path, self.config.execution, self._evaluator, target=x,
                          stance=setup.stance, end_support=setup.end_support)  # fmt: skip
            out.execution, out.execute_s = res, time.perf_counter() - t2
            self._show(Motion(label, res, self.geoms, x), path, rec_ev.expansions(),
                       {"metrics": rec})  # fmt: skip
            out.time_to_motion_s = time.perf_counter() - t0
            out.status = "executed" if res.valid else "not executable"
            out.message = (
                f"{out.status}: {planner} found {len(path)} vertices in {out.plan_s:.1f} s"
                + ("" if res.valid else f"; the motion fails ({res.reason})")
            )
            if from_page:
                self.play()
        except Exception as e:
            if not _is_user_error(e):
                raise
            out.status, out.message = "error", f"error: {e}"
        return self._report(out, from_page)

    def _release_fixed(self, out: ReleaseOutcome, planner: str, seed: int, xs: str, t0: float,
                       from_page: bool) -> ReleaseOutcome:  # fmt: skip
        """A fixed-base robot's release: the goal configuration by the driver's
        ``solve_target`` from the demonstrations (as ``mrrt plan --target``), the same trial
        as the CLI's, the path executed by the driver."""
        from ..experiments.trial import run_trial

        drv, setup, x = self.driver, self.setup, out.target
        try:
            near = np.concatenate([np.asarray(q, dtype=float) for q in self.chart_trajectories])
            try:
                goal_q = np.asarray(drv.solve_target(self.robot, setup.task, x, near), float)
            except RobotError as e:
                out.status, out.message = "unreachable", f"unreachable: {e}"
                out.solve_s = time.perf_counter() - t0
                return self._report(out, from_page)
            out.goal, out.solve_s = goal_q, time.perf_counter() - t0
            self._release.content = f"Target ({xs}) mm: planning with {planner}, seed {seed}..."
            rec_ev = _CancellableEvaluator(self._evaluator, self._stopping)
            t1 = time.perf_counter()
            rec = run_trial(setup, planner, seed, self.config.settings, robot=self.robot,
                            evaluator=rec_ev, models=self._models,
                            goal=goal_q.tolist())  # fmt: skip
            out.record, out.plan_s = rec, time.perf_counter() - t1
            if self._stopping.is_set():
                out.message = "cancelled: the viewer stopped"
                return out
            path = np.asarray(rec["path"], dtype=float)
            if not rec["success"]:
                out.status = "no path"
                out.message = f"no path: {rec['stop_reason']}"
                with self._lock:
                    self.pause()
                    exp = rec_ev.expansions()
                    legend = self.chart.show(path, exp)
                    self._legend.content = _legend_html(legend, exp, {"metrics": rec})
                    self._verdict.content = f"**no path** to ({xs}) mm: {rec['stop_reason']}"
                return self._report(out, from_page)
            t2 = time.perf_counter()
            motion = self._execute_fixed(f"{planner}, seed {seed}, to ({xs}) mm", path, x)
            out.execution, out.execute_s = motion.result, time.perf_counter() - t2
            self._show(motion, path, rec_ev.expansions(), {"metrics": rec})
            out.time_to_motion_s = time.perf_counter() - t0
            out.status = "executed" if motion.valid else "not executable"
            out.message = (
                f"{out.status}: {planner} found {len(path)} vertices in {out.plan_s:.1f} s"
                + ("" if motion.valid else f"; the motion fails ({motion.result['exec_reason']})")
            )
            if from_page:
                self.play()
        except Exception as e:
            if not _is_user_error(e):
                raise
            out.status, out.message = "error", f"error: {e}"
        return self._report(out, from_page)

    def _report(self, out: ReleaseOutcome, from_page: bool) -> ReleaseOutcome:
        self.outcome = out
        shown = "" if math.isnan(out.time_to_motion_s) else (
            f" (on the page {out.time_to_motion_s:.1f} s after the release)")  # fmt: skip
        self._release.content = f"**{out.message}**{shown}"
        self._target_label.text = out.status
        self._say(f"Target release: **{out.status}**")
        return out

    # ------------------------------------------------------------------ files

    def open_path(self, path, index: int | None = None):
        """Open a file and show it: a path from ``mrrt plan -o`` or a trajectory from ``mrrt
        execute --export`` is executed and played; a result set lists its trial records, and
        record ``index`` (default the first) is executed and played.

        Returns:
            The shown :class:`Motion`.

        Raises:
            ViewerError: the file cannot be read or shown (a one-line reason).
        """
        self._check_running()
        if path is None or not str(path).strip():
            raise ViewerError("give a file or folder to open")
        self.wait_ready()
        return self._worker.submit(self._open_job, path, index, False).result()

    def _open_job(self, path, index, from_page: bool):
        try:
            return self._open(path, index)
        except (ViewerError, RobotError) as e:
            if not from_page:
                raise
            self._say(f"Cannot open: {e}")
            return None

    def _open(self, path, index):
        from ..experiments.trial import swing_position

        if path is not None:
            opened = files.read(path, self.robot.planning_joints, self.robot.joint_names)
        elif self.opened is None or self.opened.kind != "result set":
            raise ViewerError("no result set is open")
        else:
            opened = self.opened
        if opened.kind == "result set":
            if index is None:
                index = 0
            if isinstance(index, bool) or not isinstance(index, int) or not (
                    0 <= index < len(opened.records)):  # fmt: skip
                raise ViewerError(
                    f"record {index!r}: the result set has records 0 to {len(opened.records) - 1}"
                )
            rec = opened.records[index]
            labels = tuple(files.record_label(i, r) for i, r in enumerate(opened.records))
            self.opened = opened
            self._records.options = labels
            self._records.value = labels[index]
            self._records.visible = True
            meta, q, label = files.record_meta(rec), np.asarray(rec["path"], float), labels[index]
            goal_q = rec.get("goal")
        else:
            self.opened = opened
            self._records.visible = False
            meta, q, label = opened.meta, opened.path, opened.label
            goal_q = None
        task = meta.get("task")
        if task is not None and (self.setup is None or task != self.setup.task):
            self._load(task)
        if self.setup is None:
            raise ViewerError(f"{label}: names no task, and none is loaded")
        setup = self.setup
        if self.fixed_base:
            return self._open_fixed(opened, meta, q, label, goal_q)
        stance = meta.get("stance") or setup.stance
        end_support = meta.get("end_support") or setup.end_support
        target = meta.get("target")
        if target is None and opened.kind != "trajectory":
            target = swing_position(self.robot, q[-1] if goal_q is None else goal_q, stance)
        ev = self._evaluator
        if opened.kind == "trajectory":
            res = execute_trajectory(self.robot, opened.trajectory, ev, target=target,
                                     stance=stance, end_support=end_support)  # fmt: skip
        else:
            self.robot.check(q, name=f"{label}: vertex")
            res = execute(self.robot, q, self.config.execution, ev, target=target,
                          stance=stance, end_support=end_support)  # fmt: skip
        motion = Motion(label, res, self.geoms, target)
        self._show(motion, q, None, {"metrics": meta} if meta else {})
        if target is not None:
            self._place_target(target)
        self._say(f"Opened {label}")
        return motion

    def _open_fixed(self, opened, meta: dict, q, label: str, goal_q) -> RecordedMotion:
        """Show a fixed-base robot's path: executed by its driver (the target: the file's,
        else where its goal puts the task frame)."""
        if opened.kind == "trajectory":
            raise ViewerError(f"{label}: an exported servo trajectory is a floating base's; "
                              f"robot {self.driver.name!r} is fixed-base")  # fmt: skip
        self.robot.check(q, name=f"{label}: vertex")
        target = meta.get("target")
        if target is None and goal_q is not None:
            target = self.driver.task_point(self.robot, goal_q, None)
        motion = self._execute_fixed(label, q, target)
        self._show(motion, q, None, {"metrics": meta} if meta else {})
        self._place_target(motion.target)
        self._say(f"Opened {label}")
        return motion


def _driver_of(task, robot):
    """The registry driver of ``robot`` (by its planning joints; an unregistered robot: the
    default's), else of ``task``'s robot, else the default robot's."""
    reg = registry()
    if robot is not None:
        return reg.driver(reg.robot_for_joints(getattr(robot, "planning_joints", ())))
    if task is not None:
        from ..demonstrations import as_task

        return reg.driver(as_task(task).robot)
    return reg.driver()


def _is_user_error(e: Exception) -> bool:
    """Whether a release's failure is one the page reports (a bad goal, plan or model) rather
    than a fault to raise."""
    from planners import PlannerError
    from torchmanifold import TorchManifoldError

    return isinstance(e, RobotError | PlannerError | TorchManifoldError)


def _site_pos(robot: Robot, qpos: np.ndarray, sid: int) -> np.ndarray:
    d = mujoco.MjData(robot.model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(robot.model, d)
    return d.site_xpos[sid].copy()


def _legend_html(legend: dict, expansions, extra: dict) -> str:
    rows = [
        "<div style='font-size:0.85em'>",
        "<span style='color:#282828'>&#9644;</span> demonstrations &nbsp;",
        "<span style='color:#1f77b4'>&#9644;</span> path &nbsp;",
        "<span style='color:#969696'>&#9644;</span> tree &nbsp;",
        "<span style='color:#ffc800'>&#9679;</span> vertex at the scrubber<br>",
    ]
    if expansions is None:
        rows.append("(no tree: a path opened or demonstrated, not planned here)<br>")
    if legend:
        rows.append("invalid samples:<br>")
        for reason, (c, n) in legend.items():
            rows.append(
                f"<span style='color:rgb{tuple(c)}'>&#9670;</span> {_esc(reason)}: {n}<br>"
            )
    m = extra.get("metrics") or {}
    rec_reasons = m.get("invalid_reasons") or {}
    if rec_reasons.get("outside bounds"):
        rows.append(f"outside the sampling box (not drawn): {rec_reasons['outside bounds']}<br>")
    keys = ("planner", "tree_size", "n_samples", "n_invalid", "path_length", "planning_time_s")
    facts = [f"{k} {m[k]:.3g}" if isinstance(m[k], float) else f"{k} {m[k]}"
             for k in keys if k in m]  # fmt: skip
    if facts:
        rows.append(_esc(", ".join(facts)))
    rows.append("</div>")
    return "".join(rows)


def _esc(s: str) -> str:
    return str(s).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


__all__ = ["Viewer", "Motion", "RecordedMotion", "check_port_free"]
