"""Whole-motion execution: demonstrations run as one motion, a bad segment is found, exported
trajectories replay to the same verdict."""

import csv

import imageio.v3 as iio
import numpy as np
import pytest

import robots
from robots import demonstrations
from robots.render import render_execution
from robots.sim.execution import (
    ExecutionConfig,
    execute,
    execute_trajectory,
    load_trajectory,
    save_trajectory,
    time_path,
)


def _demo_path(task: str, every: int = 10) -> np.ndarray:
    q = demonstrations.load(task).original
    path = q[::every]
    return path if np.array_equal(path[-1], q[-1]) else np.vstack([path, q[-1]])


@pytest.mark.parametrize("task", ["step", "kick"])
def test_demonstration_executes(robot, evaluator, task):
    r = execute(robot, _demo_path(task), evaluator=evaluator)
    assert r.valid, (r.reason, r.failed_segment)
    assert r.reason == "ok" and r.failed_segment is None and r.failed_time is None
    want = demonstrations.TASKS[task].end_support
    assert r.end_support == want, (r.end_support, want)
    assert r.max_tilt_deg < evaluator.config.max_tilt_deg


def test_step_end_foot_measured_in_simulation(robot, evaluator):
    """The left sole ends about 4 cm ahead of the right (the demonstration's step), and the
    error is measured against the physical pose, not the vertex."""
    r = execute(robot, _demo_path("step"), evaluator=evaluator, target=[0.04, 0.08, 0.0])
    assert 0.03 < r.swing_position[0] < 0.05, r.swing_position
    assert abs(r.swing_position[2]) < 3e-3, r.swing_position
    assert r.task_error == pytest.approx(np.linalg.norm(r.swing_position - [0.04, 0.08, 0.0]))
    assert r.task_error_mm == pytest.approx(1e3 * r.task_error)
    # the physical end differs from the commanded last vertex (servo compliance under load)
    assert np.abs(r.end_q - r.trajectory.path[-1]).max() > 1e-4


def test_bad_segment_is_found(robot, evaluator):
    """A vertex that crosses the swing leg into the stance leg: the motion fails on the
    segment that goes to it (index 5 for vertex 6), not before and not at the end."""
    path = _demo_path("step")
    path[6, 0] = robot.planning_upper[0]  # l_hip_roll at its limit: legs collide
    r = execute(robot, path, evaluator=evaluator)
    assert not r.valid
    assert r.reason == "self-collision", r.reason
    assert r.failed_segment == 5, r.failed_segment
    t = r.trajectory
    assert t.vertex_times[5] < r.failed_time <= t.vertex_times[6] + 1e-12


def test_unsettled_end_is_blamed_on_the_hold(robot, evaluator):
    """A fast last segment with a 5 ms hold: only the end fails, so the hold is blamed."""
    path = _demo_path("step")
    cfg = ExecutionConfig(speed_fraction=1.0, min_segment_time=0.005, hold_time=0.005)
    r = execute(robot, path, cfg, evaluator=evaluator)
    assert r.reason == "did not settle", r.reason
    assert r.failed_segment == len(path) - 1  # n_segments: the final hold


def test_wrong_end_support_is_reported(robot, evaluator):
    """The kick ends on the right foot: asked for double support, it fails on the hold."""
    path = _demo_path("kick")
    ok = execute(robot, path, evaluator=evaluator, end_support="right")
    assert ok.valid, ok.reason
    r = execute(robot, path, evaluator=evaluator, end_support="double")
    assert not r.valid and r.reason.startswith("wrong support: right"), r.reason
    assert r.failed_segment == len(path) - 1
    np.testing.assert_array_equal(r.qpos, ok.qpos)  # the same motion, judged differently


def test_timing_respects_speed_and_minimum(robot, evaluator):
    path = _demo_path("kick")
    cfg = ExecutionConfig(
        speed_fraction=0.4, min_segment_time=0.08, hold_time=0.3, compensate=False
    )
    t = time_path(robot, path, cfg)
    assert t.offsets is None
    dt = robot.model.opt.timestep
    assert t.dt == dt and t.targets.shape == (len(t.time), len(robot.joint_names))
    speed = np.abs(np.diff(t.targets, axis=0)).max() / dt
    assert speed <= 0.4 * robot.max_speed + 1e-9, speed
    durations = np.diff(t.vertex_times)
    assert durations.min() >= 0.08 - 1e-12, durations.min()
    np.testing.assert_allclose(
        t.targets[np.round(t.vertex_times / dt).astype(int)][:, robot.planning_index],
        path,
        atol=1e-12,
    )  # every vertex is commanded exactly at its time
    assert t.duration == pytest.approx(t.vertex_times[-1] + 0.3, abs=dt)
    assert (t.segment[-1], t.segment[0]) == (len(path) - 1, 0)
    assert (np.diff(t.segment) >= 0).all()


def test_config_validates():
    for bad in (
        {"speed_fraction": 0},
        {"speed_fraction": 1.5},
        {"min_segment_time": -1},
        {"hold_time": float("nan")},
    ):
        with pytest.raises(robots.InvalidConfigurationError, match=next(iter(bad))):
            ExecutionConfig(**bad)


def test_bad_path_is_rejected(robot):
    with pytest.raises(robots.InvalidConfigurationError):
        time_path(robot, np.zeros((3, 9)))
    with pytest.raises(robots.InvalidConfigurationError):
        time_path(robot, robot.stand[None])  # a single vertex has no segment


def test_bad_rows_of_a_loaded_trajectory_are_rejected(robot):
    from dataclasses import replace

    t = time_path(robot, _demo_path("step"))
    rows = t.targets.copy()
    rows[7, 0] = np.nan
    with pytest.raises(robots.InvalidConfigurationError, match="row 7"):
        execute_trajectory(robot, replace(t, targets=rows))


def test_export_reloads_and_replays(robot, evaluator, tmp_path):
    for path in (_demo_path("kick"), _bad_kick(robot)):
        r = execute(robot, path, evaluator=evaluator)
        csv_path, json_path = save_trajectory(r.trajectory, tmp_path / "kick.csv")
        with csv_path.open() as f:
            header = next(csv.reader(f))
        assert header == ["time", "segment", *robot.joint_names]
        loaded = load_trajectory(json_path)
        np.testing.assert_array_equal(loaded.targets, r.trajectory.targets)
        np.testing.assert_array_equal(loaded.time, r.trajectory.time)
        again = execute_trajectory(robot, loaded, evaluator)
        assert (again.valid, again.reason, again.failed_segment) == (
            r.valid,
            r.reason,
            r.failed_segment,
        )
        np.testing.assert_array_equal(again.end_qpos, r.end_qpos)


def _bad_kick(robot):
    path = _demo_path("kick")
    path[4, 0] = robot.planning_upper[0]
    return path


def test_same_input_same_result(robot, evaluator):
    path = _bad_kick(robot)
    a = execute(robot, path, evaluator=evaluator, target=[0.05, 0.08, 0.03])
    b = execute(robot, path, evaluator=evaluator, target=[0.05, 0.08, 0.03])
    np.testing.assert_array_equal(a.qpos, b.qpos)
    assert (a.reason, a.failed_segment, a.task_error) == (b.reason, b.failed_segment, b.task_error)


def test_filmstrip_and_gif_from_the_physical_motion(robot, evaluator, tmp_path):
    r = execute(robot, _demo_path("step", 20), evaluator=evaluator)
    try:
        renderer = robots.Renderer(robot, width=96, height=96)
    except robots.RenderError as e:
        pytest.skip(reason=f"headless rendering is unavailable here: {e}")
    try:
        frames = render_execution(
            robot, r, tmp_path / "s.png", tmp_path / "s.gif", n_frames=3, fps=8, renderer=renderer
        )
    finally:
        renderer.close()
    step = round(1 / (8 * r.trajectory.dt))  # every 25 control steps
    shown = list(range(0, len(r.qpos), step))
    assert len(frames) == len(shown) + (shown[-1] != len(r.qpos) - 1)
    assert iio.imread(tmp_path / "s.png").shape == (96, 3 * 96, 3)
    assert iio.imread(tmp_path / "s.gif").shape[0] == len(frames)
    assert np.abs(frames[0].astype(int) - frames[len(frames) // 2].astype(int)).mean() > 0.5


def test_compensation_commands_vertex_plus_offset(robot):
    """With compensation on, each vertex is commanded plus its sag offset, and the offsets
    are what holding the vertex costs: tau / kp, a few hundredths of a radian, never zero."""
    path = _demo_path("step")
    cfg = ExecutionConfig(landing_iterations=0)
    t = time_path(robot, path, cfg)
    dt = robot.model.opt.timestep
    rows = t.targets[np.round(t.vertex_times / dt).astype(int)]
    np.testing.assert_allclose(rows, robot.full(path) + t.offsets, atol=1e-12)
    assert t.start == pytest.approx(robot.full(path[0]), abs=1e-12)
    size = np.abs(t.offsets[:, robot.planning_index]).max(1)  # (T,)
    assert (size > 1e-3).all() and size.max() < 0.1, size
    assert np.all(robot.full(path) + t.offsets <= robot.upper + 1e-12)
    assert np.all(robot.full(path) + t.offsets >= robot.lower - 1e-12)


@pytest.mark.parametrize("task", ["step", "backstep"])
def test_compensation_brings_the_demonstration_closer(robot, evaluator, task):
    """The control: the same demonstration replayed with the bare vertices commanded and with
    the compensation; the physical end joints and the swing foot land closer to the last
    vertex with it (measured on the shipped files: 4.4 -> 2.0 mm step, 5.4 -> 1.5 backstep)."""
    from robots.experiments.trial import swing_position

    path = _demo_path(task)
    want = demonstrations.TASKS[task].end_support
    target = swing_position(robot, path[-1], "r")
    off = execute(robot, path, ExecutionConfig(compensate=False), evaluator, target, "r", want)
    on = execute(robot, path, ExecutionConfig(), evaluator, target, "r", want)
    assert off.valid and on.valid, (off.reason, on.reason)
    assert on.task_error < 0.6 * off.task_error, (on.task_error, off.task_error)
    assert on.task_error < 3e-3, on.task_error
    dq_on = np.abs(on.end_q - path[-1]).max()
    dq_off = np.abs(off.end_q - path[-1]).max()
    assert dq_on < dq_off, (dq_on, dq_off)


def test_compensation_offsets_survive_export(robot, tmp_path):
    t = time_path(robot, _demo_path("kick"), ExecutionConfig(landing_iterations=0))
    save_trajectory(t, tmp_path / "k.csv")
    back = load_trajectory(tmp_path / "k.csv")
    np.testing.assert_array_equal(back.offsets, t.offsets)
    np.testing.assert_array_equal(back.start, t.start)


def test_compensation_falls_back_to_the_bare_commands(robot, evaluator):
    """The static offsets alone hold some family steps' swing soles a millimetre up, so they
    end on one foot; execute() then plays the bare commands, which put the foot down. Where
    the compensated motion executes, it is kept."""
    from robots.demonstrations import load_family

    cfg = ExecutionConfig(landing_iterations=0)
    kept = fell_back = 0
    for demo in load_family("step").trajectories:
        path = _demo_path_of(np.asarray(demo))
        r = execute(robot, path, cfg, evaluator, stance="r", end_support="double")
        assert r.valid, r.reason
        if r.trajectory.offsets is None:
            fell_back += 1
            t = time_path(robot, path, cfg)
            bad = execute_trajectory(robot, t, evaluator, stance="r", end_support="double")
            assert bad.reason.startswith("wrong support"), bad.reason
        else:
            kept += 1
    assert kept >= 1 and fell_back >= 1, (kept, fell_back)


def _demo_path_of(q: np.ndarray, every: int = 10) -> np.ndarray:
    path = q[::every]
    return path if np.array_equal(path[-1], q[-1]) else np.vstack([path, q[-1]])
