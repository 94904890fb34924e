"""Whole-motion execution: a planned path as one timed servo trajectory, run and judged in MuJoCo.

A planned path of T vertices has T - 1 segments. Segment i (vertex i to vertex i + 1) gets

    duration_i = max(min_segment_time, max_j |q_{i+1,j} - q_{i,j}| / (speed_fraction v))

rounded up to whole control steps of the model's timestep (5 ms), with v the servos'
velocity clamp (``Robot.max_speed``): the fastest joint of the segment moves at
``speed_fraction`` of the clamp, and no segment is shorter than ``min_segment_time``. Within a
segment the servo targets move linearly from one vertex to the next, one target per control
step; the targets then pass the emulated velocity clamp of :mod:`robots.sim.servo` (a no-op
for ``speed_fraction <= 1``, kept so that a hand-made trajectory cannot command faster than
the servos can move). After the last vertex the targets are held for ``hold_time``.

Servo sag compensation (``ExecutionConfig.compensate``, on by default): under load a servo
stops short of its command by tau / kp. Each vertex's command is then the vertex plus the
offset that holds the robot at it (:func:`robots.sim.compensation.servo_offsets`: the
steady-state actuator torques measured in MuJoCo, divided by kp); the offsets are
interpolated between vertices like the vertices; :func:`execute` then corrects the landing
from rehearsals (``landing_iterations``). The path itself, and so the configurations the joints
are to reach, is unchanged; ``compensate=False`` commands the bare vertices. A compensated
motion that fails where the bare one executes (a double-support goal whose swing sole, held up
by the offsets, ends unloaded) falls back to the bare commands: ``result.trajectory.offsets``
is then None.

The robot starts at rest, placed on its foot at the first vertex exactly as
:class:`RolloutEvaluator` places an expansion's start, and runs the whole trajectory as
one MuJoCo rollout: no re-placement between segments. The evaluator's own judge
(:meth:`RolloutEvaluator.judge`, its thresholds in :class:`RolloutConfig`) decides the whole
motion; the first failing segment is the first segment at whose end the motion so far already
fails (every criterion but "did not settle" can only get worse as the motion goes on).
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from ..exceptions import InvalidConfigurationError, RobotError
from .compensation import learn_landing, servo_offsets
from .model import Robot
from .rollout import FULL, RolloutConfig, RolloutEvaluator, state_offset
from .support import BySide, Support

FORMAT = "manifold-rrt.timed-trajectory"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class ExecutionConfig:
    """How a path is timed for execution.

    Attributes:
        speed_fraction: fraction of the servo clamp the fastest joint of a segment moves at,
            in (0, 1].
        min_segment_time: shortest segment [s] (0.05 s: ten 5 ms control steps).
        hold_time: time the last vertex is held after the motion, for "did not settle" [s].
        max_speed: the servos' velocity clamp [rad/s]; None: the robot's (``Robot.max_speed``).
        compensate: command each vertex plus the offset that holds the robot there against
            its load (see the module docstring); False: command the bare vertices.
        compensation_iterations: rounds of the offsets' fixed point (>= 1; the README gives
            the joint error they leave).
        compensation_settle_time: time each round holds a vertex before its torques are
            read [s].
        landing_iterations: corrections of the landing from the measured swing-foot error
            (:func:`robots.sim.compensation.learn_landing`; with ``compensate`` only; 0: off).
    """

    speed_fraction: float = 0.5
    min_segment_time: float = 0.05
    hold_time: float = 0.5
    max_speed: float | None = None
    compensate: bool = True
    compensation_iterations: int = 3
    compensation_settle_time: float = 0.3
    landing_iterations: int = 3

    def __post_init__(self) -> None:
        if not isinstance(self.compensate, bool):
            raise InvalidConfigurationError(
                f"compensate must be True or False; got {self.compensate!r}"
            )
        for name, least in (("compensation_iterations", 1), ("landing_iterations", 0)):
            it = getattr(self, name)
            if isinstance(it, bool) or not isinstance(it, int) or it < least:
                raise InvalidConfigurationError(f"{name} must be an integer >= {least}; got {it!r}")
        names = ("speed_fraction", "min_segment_time", "hold_time", "max_speed",
                 "compensation_settle_time")  # fmt: skip
        for name in names:
            v = getattr(self, name)
            if name == "max_speed" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InvalidConfigurationError(f"{name} must be a finite number; got {v!r}")
            if v <= 0:
                raise InvalidConfigurationError(f"{name} must be > 0; got {v!r}")
        if self.speed_fraction > 1:
            raise InvalidConfigurationError(
                f"speed_fraction must be in (0, 1]; got {self.speed_fraction!r}"
            )


@dataclass(frozen=True)
class TimedTrajectory:
    """Servo targets at every control step of a whole motion.

    Attributes:
        time: (S + 1,) time of each row [s]; row 0 (t = 0) is the start pose, row k the target
            commanded for the control step that ends at k dt.
        targets: (S + 1, J) servo targets of all J actuated joints [rad].
        segment: (S + 1,) segment each row belongs to: 0..T-2 for the motion (row 0 belongs to
            segment 0), T - 1 for the final hold.
        joint_names: the J actuated joints, the columns of ``targets``.
        path: (T, dim) the planned vertices [rad].
        vertex_times: (T,) time each vertex is commanded to be reached [s].
        dt: control period [s] (the model's timestep).
        config: the timing settings.
        offsets: (T, J) the servo sag compensation added to each vertex's command (static
            offsets, plus any landing correction) [rad], or None (the bare vertices were
            commanded).
    """

    time: np.ndarray
    targets: np.ndarray
    segment: np.ndarray
    joint_names: tuple[str, ...]
    path: np.ndarray
    vertex_times: np.ndarray
    dt: float
    config: ExecutionConfig
    offsets: np.ndarray | None = None

    @property
    def start(self) -> np.ndarray:
        """(J,) the physical start pose of all actuated joints: the first vertex (row 0 of
        ``targets`` less its compensation) [rad]."""
        return self.targets[0] if self.offsets is None else self.targets[0] - self.offsets[0]

    @property
    def n_segments(self) -> int:
        """T - 1, segments of the path (the final hold not counted)."""
        return len(self.path) - 1

    @property
    def duration(self) -> float:
        """Total time, final hold included [s]."""
        return float(self.time[-1])


@dataclass
class ExecutionResult:
    """Outcome of one continuous execution.

    Attributes:
        valid: the whole motion, final hold included, passed every check.
        reason: "ok" or the evaluator's reason ("fell", "tilt", "gyro", "self-collision",
            "ground contact other than the feet", "support lost", "did not settle"), or
            "wrong support: ..." when an ``end_support`` was asked for and not met.
        failed_segment: None if valid; else the first segment i (vertex i -> i + 1) by whose
            end the motion had failed, or ``n_segments`` when only the final hold failed
            ("did not settle", "wrong support").
        failed_time: time of the end of that segment [s], or None.
        end_qpos: (nq,) physical MuJoCo position at the end.
        end_q: (dim,) physical planning joints at the end [rad].
        foot_poses: {side: (4, 4)} physical sole poses at the end, world frame (a
            :class:`BySide`: keys are :class:`Support` sides, "l"/"r" also answer).
        end_support: "left", "right", "double" or "none" at the end.
        swing_position: (3,) the swing sole's centre in the stance frame at the end [m]
            (origin at the stance sole's centre, z up, x along the stance sole's heading).
        swing_yaw: swing sole's yaw relative to the stance sole at the end [rad].
        task_error: |swing_position - target| [m] if a target was given, else None.
        max_tilt_deg: largest tilt of the root body [deg].
        max_gyro: largest angular rate of the root body [rad/s].
        placed_stance: the foot the start was placed on (a :class:`Support` side).
        qpos: (S + 1, nq) physical positions at every control step (row 0: the start).
        trajectory: the executed :class:`TimedTrajectory`.
    """

    valid: bool
    reason: str
    failed_segment: int | None
    failed_time: float | None
    end_qpos: np.ndarray
    end_q: np.ndarray
    foot_poses: dict[str, np.ndarray]
    end_support: str
    swing_position: np.ndarray
    swing_yaw: float
    task_error: float | None
    max_tilt_deg: float
    max_gyro: float
    placed_stance: Support
    qpos: np.ndarray
    trajectory: TimedTrajectory

    @property
    def task_error_mm(self) -> float | None:
        """task_error in [mm], or None."""
        return None if self.task_error is None else 1e3 * self.task_error


def time_path(
    robot: Robot, path, config: ExecutionConfig | None = None, offsets=None
) -> TimedTrajectory:
    """Time a planned path for execution (see the module docstring for the timing model).

    Args:
        robot: the robot (its timestep, joint names and servo limits).
        path: (T, dim) planning configurations, T >= 2 [rad].
        config: timing settings.
        offsets: (T, J) command offsets per vertex [rad] to use as they are; None: the static
            sag compensation where ``config.compensate``, else none.

    Returns:
        A :class:`TimedTrajectory`.

    Raises:
        InvalidConfigurationError: the path has the wrong shape, NaN or a joint out of limits.
    """
    cfg = config or ExecutionConfig()
    path = np.asarray(robot.check(np.asarray(path, dtype=float), "path"), dtype=float)
    if path.ndim != 2 or len(path) < 2:
        raise InvalidConfigurationError(
            f"path must have shape (T, {robot.dim}), T >= 2; got {path.shape}"
        )
    dt = float(robot.model.opt.timestep)
    max_speed = robot.max_speed if cfg.max_speed is None else cfg.max_speed
    speed = cfg.speed_fraction * max_speed
    commands = robot.full(path)  # (T, J)
    if offsets is None and cfg.compensate:
        offsets = servo_offsets(
            robot, path, cfg.compensation_iterations, cfg.compensation_settle_time
        )
    if offsets is not None:
        offsets = np.asarray(offsets, dtype=float)
        if offsets.shape != commands.shape or not np.isfinite(offsets).all():
            raise InvalidConfigurationError(
                f"offsets must be finite of shape {commands.shape}; got {offsets.shape}"
            )
        commands = commands + offsets
    rows, seg = [commands[0][None]], [np.zeros(1, dtype=int)]
    vertex_steps = [0]
    for i in range(len(path) - 1):
        a, b = path[i], path[i + 1]
        duration = max(cfg.min_segment_time, float(np.abs(b - a).max()) / speed)
        n = max(1, math.ceil(duration / dt - 1e-9))
        frac = np.arange(1, n + 1)[:, None] / n
        rows.append(commands[i] + frac * (commands[i + 1] - commands[i]))  # (n, J)
        seg.append(np.full(n, i))
        vertex_steps.append(vertex_steps[-1] + n)
    n_hold = math.ceil(cfg.hold_time / dt - 1e-9)
    rows.append(np.repeat(commands[-1][None], n_hold, axis=0))
    seg.append(np.full(n_hold, len(path) - 1))
    targets = _clamp(np.concatenate(rows), dt, max_speed, robot.servo_gain)
    n_rows = len(targets)
    return TimedTrajectory(
        time=np.arange(n_rows) * dt,
        targets=targets,
        segment=np.concatenate(seg),
        joint_names=tuple(robot.joint_names),
        path=path,
        vertex_times=np.array(vertex_steps) * dt,
        dt=dt,
        config=cfg,
        offsets=offsets,
    )


def _clamp(targets: np.ndarray, dt: float, max_speed: float, gain: np.ndarray) -> np.ndarray:
    """Rate-limit (S + 1, J) targets as :func:`robots.sim.servo.servo_targets` does for one step:
    the first command may lead the start by max_speed (dt + 1 / P), later ones move at most
    max_speed dt per step."""
    out = targets.copy()
    lead = max_speed * (dt + 1.0 / gain)  # (J,) servo gains P [1/s]
    out[1] = np.clip(targets[1], targets[0] - lead, targets[0] + lead) if len(out) > 1 else out[0]
    for k in range(2, len(out)):
        out[k] = out[k - 1] + np.clip(targets[k] - out[k - 1], -max_speed * dt, max_speed * dt)
    return out


def execute(
    robot: Robot,
    path,
    config: ExecutionConfig | None = None,
    evaluator: RolloutEvaluator | None = None,
    target=None,
    stance: str = Support.RIGHT,
    end_support: str | None = None,
) -> ExecutionResult:
    """Time a path and run it as one continuous motion (see :func:`execute_trajectory`).

    Args:
        robot: the robot.
        path: (T, dim) planning configurations [rad].
        config: timing settings.
        evaluator: whose thresholds judge the motion; default a fresh ``RolloutEvaluator``
            with the default :class:`RolloutConfig`.
        target: optional (3,) swing-sole target in the stance frame [m].
        stance: the task's stance foot (a :class:`Support` side, or "l"/"r"), for the
            task-space error; the other foot is the swing foot.
        end_support: optional support phase the motion must end in ("double", "left",
            "right"), e.g. ``robots.demonstrations.TASKS[task].end_support``.
    """
    cfg = config or ExecutionConfig()
    traj = time_path(robot, path, cfg)
    own = evaluator is None
    ev = evaluator or RolloutEvaluator(robot, RolloutConfig(nthread=1))

    def run(t: TimedTrajectory) -> ExecutionResult:
        return execute_trajectory(robot, t, ev, target, stance, end_support)

    try:
        if not cfg.compensate:
            return run(traj)
        res = learn_landing(robot, traj, run, stance, cfg.landing_iterations, end_support)[1]
        if res.valid:
            return res
        # compensation must not cost the motion: the bare commands, where they execute
        bare = run(time_path(robot, path, replace(cfg, compensate=False)))
        return bare if bare.valid else res
    finally:
        if own:
            ev.close()


def execute_trajectory(
    robot: Robot,
    trajectory: TimedTrajectory,
    evaluator: RolloutEvaluator | None = None,
    target=None,
    stance: str = Support.RIGHT,
    end_support: str | None = None,
) -> ExecutionResult:
    """Run a timed trajectory in MuJoCo from a static start and judge the whole motion.

    The start is the evaluator's: ``robot.place_on_foot(path[0])`` (auto stance), at rest.
    Then every row of ``trajectory.targets`` after the first is one control step.

    Args:
        robot: the robot.
        trajectory: from :func:`time_path` or :func:`load_trajectory`.
        evaluator: whose thresholds judge the motion; default a fresh ``RolloutEvaluator``.
        target: optional (3,) swing-sole target in the stance frame [m].
        stance: the task's stance foot (a :class:`Support` side or "l"/"r") for
            ``swing_position`` and the error.
        end_support: optional support phase the motion must end in; a motion that passes
            every check but ends in another support gets the reason "wrong support: <got>
            (the task ends in <wanted>)", blamed on the final hold.

    Returns:
        An :class:`ExecutionResult`; a motion that fails is a result, not an exception.

    Raises:
        InvalidConfigurationError: a target row has NaN or a joint outside its limits, or a bad
            stance or task target.
        RobotError: the trajectory's joints are not the robot's.
    """
    try:
        stance = Support.side(stance)
        end_support = None if end_support is None else Support(end_support)
    except (ValueError, RobotError) as e:
        raise InvalidConfigurationError(f"bad stance or end_support: {e}") from None
    if tuple(trajectory.joint_names) != tuple(robot.joint_names):
        raise RobotError(
            f"trajectory joints {trajectory.joint_names} differ from the robot's "
            f"{robot.joint_names}"
        )
    bad = [(k, v) for k, v in enumerate(robot.violations(trajectory.targets)) if v]
    if bad:
        raise InvalidConfigurationError(f"trajectory row {bad[0][0]}: {bad[0][1]}")
    if target is not None:
        target = np.asarray(target, dtype=float)
        if target.shape != (3,) or not np.isfinite(target).all():
            raise InvalidConfigurationError(f"target must be a finite (3,) array; got {target}")
    own = evaluator is None
    ev = evaluator or RolloutEvaluator(robot, RolloutConfig(nthread=1))
    try:
        return _run(robot, trajectory, ev, target, stance, end_support)
    finally:
        if own:
            ev.close()


def _run(robot, traj: TimedTrajectory, ev, target, stance, end_support) -> ExecutionResult:
    m = robot.model
    start = traj.start
    placed = robot.place_on_foot(start[robot.planning_index])
    d = mujoco.MjData(m)
    r0 = robot.root_qpos
    d.qpos[:] = robot.qpos(start, placed.qpos[r0 : r0 + 7])
    d.qvel[:] = 0
    init = np.empty(mujoco.mj_stateSize(m, FULL))
    iq = state_offset(m, mujoco.mjtState.mjSTATE_QPOS)
    mujoco.mj_getState(m, d, init, FULL)
    ctrl = traj.targets[1:]  # (S, J)
    state, sens = mj_rollout.rollout(m, d, init[None], ctrl[None])  # (1, S, nstate)
    reason, support, tilt, gyro = ev.judge(state, sens)[0]
    failed_segment = failed_time = None
    if reason == "ok" and end_support is not None and support != end_support:
        reason = f"wrong support: {support} (the task ends in {end_support})"
        failed_segment, failed_time = traj.n_segments, traj.duration
    elif reason != "ok":
        failed_segment, failed_time = traj.n_segments, traj.duration
        # segment i ends at row vertex_steps[i + 1], i.e. after that many control steps
        ends = np.round(traj.vertex_times[1:] / traj.dt).astype(int)
        for i, n in enumerate(ends):
            r = ev.judge(state[:, :n], sens[:, :n])[0][0]
            if r not in ("ok", "did not settle"):
                failed_segment, failed_time, reason = i, float(traj.time[n]), r
                break
    qpos = np.concatenate([init[None, iq : iq + m.nq], state[0, :, iq : iq + m.nq]])
    mujoco.mj_setState(m, d, state[0, -1], FULL)
    mujoco.mj_forward(m, d)
    feet = BySide()
    for side, sid in robot.sites.items():
        t = np.eye(4)
        t[:3, :3], t[:3, 3] = d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid]
        feet[side] = t
    swing_pos, swing_yaw = relative_swing(feet, stance)
    err = None if target is None else float(np.linalg.norm(swing_pos - target))
    return ExecutionResult(
        valid=reason == "ok",
        reason=reason,
        failed_segment=failed_segment,
        failed_time=failed_time,
        end_qpos=qpos[-1].copy(),
        end_q=qpos[-1, robot.qpos_index[robot.planning_index]].copy(),
        foot_poses=feet,
        end_support=support,
        swing_position=swing_pos,
        swing_yaw=swing_yaw,
        task_error=err,
        max_tilt_deg=tilt,
        max_gyro=gyro,
        placed_stance=placed.stance,
        qpos=qpos,
        trajectory=traj,
    )


def relative_swing(feet: dict, stance=Support.RIGHT) -> tuple[np.ndarray, float]:
    """The swing sole relative to the stance sole, in the stance frame.

    The stance frame has its origin at the stance sole's centre, z up (world), and x along the
    stance sole's heading: p = R_z(-psi_s) (p_swing - p_stance), yaw = psi_swing - psi_s
    wrapped to (-pi, pi].

    Args:
        feet: {side: (4, 4)} sole poses in any common frame with z up (keys: :class:`Support`
            sides or "l"/"r").
        stance: the stance foot, a :class:`Support` side or "l"/"r".

    Returns:
        (3,) position [m] and yaw [rad].
    """
    feet = BySide({Support.side(k): v for k, v in feet.items()})
    stance = Support.side(stance)
    ts, tw = np.asarray(feet[stance]), np.asarray(feet[stance.other])
    psi = math.atan2(ts[1, 0], ts[0, 0])
    c, s = math.cos(psi), math.sin(psi)
    rz_t = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    pos = rz_t @ (tw[:3, 3] - ts[:3, 3])
    yaw = math.atan2(tw[1, 0], tw[0, 0]) - psi
    return pos, float(math.atan2(math.sin(yaw), math.cos(yaw)))


def swing_position(robot: Robot, q, stance=Support.RIGHT) -> np.ndarray:
    """(3,) the swing sole's centre in the stance frame for a configuration (dim,) [rad]
    placed statically on the stance foot [m] (the frame of :func:`relative_swing`)."""
    placed = robot.place_on_foot(np.asarray(q, dtype=float), stance)
    d = mujoco.MjData(robot.model)
    d.qpos[:] = placed.qpos
    mujoco.mj_kinematics(robot.model, d)
    feet = BySide()
    for side, sid in robot.sites.items():
        tf = np.eye(4)
        tf[:3, :3], tf[:3, 3] = d.site_xmat[sid].reshape(3, 3), d.site_xpos[sid]
        feet[side] = tf
    return relative_swing(feet, stance)[0]


def fastest_target_step(robot, trajectory: TimedTrajectory) -> tuple[float, int, str, float]:
    """The largest servo-target change between two control steps, against what the servos'
    velocity clamp lets a target move (``max_speed * dt``; the first step may also lead by the
    servo lag ``max_speed / P``, as :func:`time_path` makes it). A hand-edited trajectory that
    exceeds it commands what the servos cannot follow: the robot lags the trajectory.

    Returns:
        ``(excess, row, joint, step)``: the step's ratio to its limit (> 1: beyond it), the row
        it ends at, the joint's name and the step [rad].
    """
    if len(trajectory.targets) < 2:
        return 0.0, 0, trajectory.joint_names[0], 0.0
    steps = np.abs(np.diff(trajectory.targets, axis=0))  # (S, J) [rad]
    limit = np.full_like(steps, robot.max_speed * trajectory.dt)
    limit[0] += robot.max_speed / np.asarray(robot.servo_gain, dtype=float)
    ratio = steps / limit
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return float(ratio[k, j]), int(k) + 1, trajectory.joint_names[j], float(steps[k, j])


def save_trajectory(trajectory: TimedTrajectory, path) -> tuple[Path, Path]:
    """Write a timed trajectory as CSV (any tool) plus a JSON sidecar with its metadata.

    The CSV has a header ``time, segment, <joint names>`` and one row per control step, numbers
    written with ``repr`` precision (a float64 round trip). The JSON (same stem) holds the
    format, dt, joint names, timing settings, the planned vertices and their times.

    Args:
        trajectory: the trajectory.
        path: the CSV path (a ``.json`` with the same stem is written beside it).

    Returns:
        The CSV and JSON paths.
    """
    csv_path = Path(path)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    json_path = csv_path.with_suffix(".json")
    tmp_csv = csv_path.with_name(f".{csv_path.name}.tmp")
    with tmp_csv.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "segment", *trajectory.joint_names])
        for t, s, row in zip(trajectory.time, trajectory.segment, trajectory.targets, strict=True):
            w.writerow([f"{t:.17g}", int(s), *(f"{v:.17g}" for v in row)])
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "csv": csv_path.name,
        "dt": trajectory.dt,
        "joint_names": list(trajectory.joint_names),
        "config": asdict(trajectory.config),
        "path": trajectory.path.tolist(),
        "vertex_times": trajectory.vertex_times.tolist(),
        "n_rows": len(trajectory.time),
        "offsets": None if trajectory.offsets is None else trajectory.offsets.tolist(),
    }
    tmp_json = json_path.with_name(f".{json_path.name}.tmp")
    tmp_json.write_text(json.dumps(meta, indent=1))
    # each file appears whole; the sidecar's n_rows makes a CSV from another save detectable
    os.replace(tmp_csv, csv_path)
    os.replace(tmp_json, json_path)
    return csv_path, json_path


def load_trajectory(path) -> TimedTrajectory:
    """Read a trajectory written by :func:`save_trajectory` (the CSV or its JSON sidecar).

    Raises:
        RobotError: the JSON is not of this format or version, or the CSV does not match it.
    """
    p = Path(path)
    json_path, csv_path = p.with_suffix(".json"), p.with_suffix(".csv")
    try:
        meta = json.loads(json_path.read_text(encoding="utf-8-sig"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise RobotError(f"{json_path}: not a readable JSON file: {e}") from None
    if not isinstance(meta, dict):
        raise RobotError(f"{json_path}: not a {FORMAT} file (a JSON {type(meta).__name__})")
    if meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise RobotError(
            f"{json_path}: not a {FORMAT} file of version {FORMAT_VERSION} "
            f"(format {meta.get('format')!r}, version {meta.get('format_version')!r})"
        )
    try:
        with csv_path.open(newline="", encoding="utf-8-sig") as f:  # a spreadsheet's BOM too
            rows = [r for r in csv.reader(f) if r]
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise RobotError(f"{csv_path}: cannot read the CSV: {e}") from None
    if len(rows) < 3:
        raise RobotError(f"{csv_path}: {max(len(rows) - 1, 0)} data rows; a trajectory has >= 2")
    try:
        body = np.array(rows[1:], dtype=float)
    except ValueError as e:  # a cell that is not a number, or rows of different lengths
        raise RobotError(f"{csv_path}: not a table of numbers below its header ({e})") from None
    try:
        names, header = list(meta["joint_names"]), rows[0]
        if body.ndim != 2 or header != ["time", "segment", *names] or len(body) != meta["n_rows"]:
            raise RobotError(f"{csv_path}: header or row count differs from {json_path.name}")
        if not np.isfinite(body).all():
            raise RobotError(f"{csv_path}: holds a value that is not a finite number")
        return TimedTrajectory(
            time=body[:, 0],
            targets=body[:, 2:],
            segment=body[:, 1].astype(int),
            joint_names=tuple(names),
            path=np.array(meta["path"], dtype=float),
            vertex_times=np.array(meta["vertex_times"], dtype=float),
            dt=float(meta["dt"]),
            config=ExecutionConfig(**meta["config"]),
            offsets=None if meta.get("offsets") is None else np.array(meta["offsets"]),
        )
    except RobotError:
        raise
    except (KeyError, TypeError, ValueError) as e:  # a field missing, or the wrong type
        raise RobotError(f"{csv_path} with {json_path.name}: {type(e).__name__}: {e}") from None


__all__ = [
    "ExecutionConfig",
    "TimedTrajectory",
    "ExecutionResult",
    "time_path",
    "execute",
    "execute_trajectory",
    "relative_swing",
    "swing_position",
    "save_trajectory",
    "load_trajectory",
    "fastest_target_step",
]
