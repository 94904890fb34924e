"""The browser viewer: headless Chromium renders the page, the timeline moves the robot, a target
release plans and executes a motion that reaches the page, files open by path, and stopping
leaves no thread, process or port behind.

Skipped where viser (the [viewer] extra) or Chromium is missing. Set MRRT_VIEWER_SCREENSHOT to
a PNG path to keep the page's screenshot (the README's docs/viewer.png comes from here).
"""

import ast
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer needs the [viewer] extra (viser)")

from robots.exceptions import ViewerError  # noqa: E402
from robots.experiments.cli import main  # noqa: E402
from robots.experiments.trial import PlannerSettings, swing_position  # noqa: E402
from robots.viewer import Viewer, ViewerConfig  # noqa: E402
from robots.viewer.browser import HeadlessBrowser, find_browser  # noqa: E402
from torchmanifold import LSMLConfig  # noqa: E402

ROOT = Path(__file__).parents[2]
FAST_LSML = LSMLConfig(n_iter=10, n_restarts=1, n_centres=20)  # a real, quickly trained manifold
PANEL_PX = 340  # the GUI panel on the right of the page; the 3-D scene is left of it
needs_browser = pytest.mark.skipif(
    find_browser() is None,
    reason="no Chromium (Debian: apt-get install chromium; scripts/bootstrap.sh does it as root)",
)


def _refused(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(2)
        return s.connect_ex(("127.0.0.1", port)) != 0


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("models")


@pytest.fixture(scope="module")
def viewer(cache):
    v = Viewer("step", ViewerConfig(port=0, cache_dir=str(cache), lsml=FAST_LSML))
    yield v
    v.stop()


def _scene(img: np.ndarray) -> np.ndarray:
    return img[:, : img.shape[1] - PANEL_PX].astype(int)


def _robot(img: np.ndarray) -> np.ndarray:
    """The left of the scene, where the robot stands (the chart is drawn right of it)."""
    return img[:, : int(0.45 * img.shape[1])].astype(int)


@needs_browser
def test_page_renders_moves_with_the_timeline_and_plans_on_release(viewer):
    """The page draws the robot and chart (not blank), a later timeline position draws a
    different pose, and a target release returns a plan whose motion reaches the page."""
    with HeadlessBrowser(1280, 800) as b:
        b.open(viewer.url)
        b.dismiss_notifications()
        viewer.set_time(0.0)
        a = b.settled_screenshot()
        scene = _scene(a)
        non_white = (scene.min(-1) < 235).mean()
        assert non_white > 0.02 and scene.std() > 10, f"blank page: {non_white:.3%} drawn"
        viewer.set_time(0.6 * viewer.motion.duration)
        c = b.settled_screenshot()
        moved = (np.abs(_robot(c) - _robot(a)).max(-1) > 30).sum()  # the robot, not the chart
        print(f"{moved} pixels of the robot changed between t = 0 and t = 60 %")
        assert moved > 500, f"only {moved} pixels of the robot changed between two times"

        x = swing_position(viewer.robot, viewer.setup.goal, viewer.setup.stance) + [0, 2e-3, 0]
        t0 = time.perf_counter()
        out = viewer.release_target(x)
        assert out.planned, out.message
        assert out.status in ("executed", "not executable")
        assert out.record["tree_size"] > 1 and out.record["planner"] == "mRRT"
        assert viewer.motion.result is out.execution and viewer.motion.label.startswith("mRRT")
        # the page shows the new motion: its first frame differs from the old one's
        shot, polls = c, 0
        while polls < 40 and (np.abs(_scene(shot) - _scene(c)).max(-1) > 30).sum() <= 200:
            shot, polls = b.screenshot(), polls + 1
        on_page = time.perf_counter() - t0
        assert polls < 40, "the page never showed the planned motion"
        print(f"release -> motion sent {out.time_to_motion_s:.2f} s, seen in the browser "
              f"{on_page:.2f} s (solve {out.solve_s:.2f}, plan {out.plan_s:.2f}, execute "
              f"{out.execute_s:.2f} s)")  # fmt: skip
        viewer.set_time(0.5 * viewer.motion.duration)
        b.dismiss_notifications()  # viser's notice that WebGL runs in software
        final = b.settled_screenshot()
        if os.environ.get("MRRT_VIEWER_SCREENSHOT"):
            import imageio.v3 as iio

            iio.imwrite(os.environ["MRRT_VIEWER_SCREENSHOT"], final)


def test_unreachable_target_is_reported_and_keeps_the_motion(viewer):
    shown = viewer.motion
    x = swing_position(viewer.robot, viewer.setup.goal, viewer.setup.stance) + [0.2, 0, 0]
    out = viewer.release_target(x)
    assert out.status == "unreachable" and out.message.startswith("unreachable: best error")
    assert out.record is None and viewer.motion is shown
    assert viewer._release.content.startswith("**unreachable")


def test_bad_input_is_one_line_before_any_work(viewer):
    with pytest.raises(ViewerError, match="target must be 3 finite numbers"):
        viewer.release_target([0.0, np.nan, 0.0])
    with pytest.raises(ViewerError, match="time must be a finite number"):
        viewer.set_time(float("inf"))
    with pytest.raises(ViewerError, match="port must be an integer in"):
        ViewerConfig(port=70000)
    with pytest.raises(ViewerError, match=f"port {viewer.port} on 127.0.0.1 is in use"):
        Viewer("step", ViewerConfig(port=viewer.port))
    with pytest.raises(ViewerError, match="no such file"):
        viewer.open_path("/nonexistent/plan.json")


def test_files_from_plan_execute_and_a_result_set_open_by_path(viewer, tmp_path):
    """`mrrt plan -o` on the viewer's manifold, `mrrt execute --export` of it, and a one-trial
    result set: each opens, executes in MuJoCo and plays."""
    from robots.experiments.trial import TrialWorker
    from robots.runner import Job, ResultSet, RunnerConfig, run_jobs

    ckpt = viewer.setup.checkpoint
    plan = tmp_path / "plan.json"
    assert main(["plan", "--model", ckpt, "--demos", "step", "-o", str(plan)]) == 0
    m = viewer.open_path(plan)
    assert m.label == "plan plan.json" and len(m.path) > 1 and m.duration > 0
    assert "Verdict" in viewer._verdict.content and "foot error" in viewer._verdict.content
    traj = tmp_path / "traj.csv"
    main(["execute", str(plan), "--export", str(traj)])
    m2 = viewer.open_path(traj)
    np.testing.assert_allclose(m2.path, m.path)
    assert m2.duration == pytest.approx(m.duration)
    out = tmp_path / "set"
    with ResultSet(out) as rs:
        job = Job("step/mRRT/0", {"setup": viewer.setup.job_json(), "planner": "mRRT", "seed": 1,
                                  "settings": PlannerSettings(max_iterations=500).to_json()})
        run_jobs([job], TrialWorker, RunnerConfig(records_path=rs.records_path))
        rs.commit("one trial")
    m3 = viewer.open_path(out, index=0)
    assert m3.label.startswith("0: step mRRT seed 1") and viewer._records.visible
    with pytest.raises(ViewerError, match="records 0 to 0"):
        viewer.open_path(out, index=3)


def test_stop_leaves_no_thread_and_no_port(cache):
    before = {t.ident for t in threading.enumerate()}
    v = Viewer("step", ViewerConfig(port=0, cache_dir=str(cache), lsml=FAST_LSML))
    port = v.port
    with urllib.request.urlopen(v.url, timeout=10) as r:
        assert r.status == 200 and b"<html" in r.read().lower()
    v.play()
    v.stop()
    v.stop()  # idempotent
    assert _refused(port), f"port {port} still accepts connections"
    left = [t for t in threading.enumerate() if t.ident not in before]
    for _ in range(50):  # viser's callback pool winds down just after stop()
        left = [t for t in left if t.is_alive()]
        if not left:
            break
        time.sleep(0.1)
    assert not left, f"threads left: {[t.name for t in left]}"
    with pytest.raises(ViewerError, match="stopped"):
        v.set_time(0.0)


def test_cli_answers_http_then_stops_on_ctrl_c(tmp_path):
    """`mrrt view --port 0` prints its URL, answers HTTP while the manifold is still loading,
    and Ctrl-C (SIGINT) stops it with status 0, the port closed."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    p = subprocess.Popen(
        [sys.executable, "-m", "robots.experiments", "view", "--port", "0", "--cache",
         str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
    )  # fmt: skip
    try:
        line = p.stdout.readline()
        assert line.startswith("mrrt view: http://127.0.0.1:"), line + p.stderr.read()
        url = line.split()[2]
        with urllib.request.urlopen(url, timeout=30) as r:
            assert r.status == 200
        print(f"mrrt view answered HTTP {time.perf_counter() - t0:.1f} s after its start")
        port = int(url.rstrip("/").rsplit(":", 1)[1])
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0, err
    assert "mrrt view: stopped" in out and "Traceback" not in err
    assert _refused(port)


def test_help_and_parser_build_import_nothing_heavy():
    """`mrrt view --help` works, and the subcommand's module imports no torch, MuJoCo or viser
    at its top level (they load when the viewer starts)."""
    assert main(["view", "--help"]) == 0
    tree = ast.parse((ROOT / "robots" / "viewer" / "cli.py").read_text())
    top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    mods = {a.name for n in top if isinstance(n, ast.Import) for a in n.names}
    mods |= {n.module for n in top if isinstance(n, ast.ImportFrom)}
    outside = {m.split(".")[0] for m in mods} - set(sys.stdlib_module_names) - {"experiments"}
    assert not outside, f"top-level imports beyond the standard library: {outside}"
    r = subprocess.run([sys.executable, "-c", "import robots.viewer, sys; "
                        "print('viser' in sys.modules)"], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)  # fmt: skip
    assert r.stdout.strip() == "False", r.stderr


# ---------------------------------------------------------------- a fixed-base robot (carry)

ARM_LSML = LSMLConfig(n_iter=5, n_restarts=1, n_centres=10)  # a real, quickly trained manifold


def _tool_body(v) -> int:
    m = v.robot.model
    return int(m.site_bodyid[m.site("tool").id])


@pytest.fixture(scope="module")
def arm_viewer(cache):
    """The carry task's viewer; its releases plan with few iterations (the cheap tests)."""
    v = Viewer("carry", ViewerConfig(port=0, cache_dir=str(cache), lsml=ARM_LSML,
                                     settings=PlannerSettings(max_iterations=5)))  # fmt: skip
    yield v
    v.stop()


def test_a_fixed_base_task_shows_its_robot_and_plays_its_first_demonstration(arm_viewer):
    """`carry` loads the task's robot (not the default one) with the table and the obstacle,
    executes its first demonstration through the driver, and the target sits at the tool site
    of the task's goal in the world frame; a later time poses the tool elsewhere."""
    v = arm_viewer
    m = v.robot.model
    assert v.driver.name == "arm" and v.driver.fixed_base and v.geoms.robot is v.robot
    names = {m.geom(int(h.name.rsplit("geom", 1)[1])).name for h in v.geoms.geoms}
    assert {"table", "obstacle", "tool", "link0"} <= names
    assert v.motion.label == "carry: the original demonstration, executed"
    assert v.motion.valid, v.motion.verdict()
    np.testing.assert_allclose(v.motion.path, v.chart_trajectories[0])
    assert "Task-space error" in v._verdict.content and "tilt_deg" in v._verdict.content
    goal = v.driver.task_point(v.robot, v.setup.goal, None)
    np.testing.assert_allclose(v.target.position, goal, atol=1e-6)
    tool = _tool_body(v)
    v.set_time(0.0)
    a = np.array(v.geoms.bodies[tool].position)
    v.set_time(0.6 * v.motion.duration)
    b = np.array(v.geoms.bodies[tool].position)
    assert np.linalg.norm(a - b) > 0.02, "the tool did not move along the demonstration"


def test_a_fixed_base_release_reports_unreachable_and_no_path(arm_viewer):
    """A target the tool cannot reach is "unreachable" (the driver's IK), one it can reach is
    planned by the CLI's trial (5 iterations: no path here), the motion kept either way."""
    v = arm_viewer
    shown = v.motion
    out = v.release_target([2.0, 0.0, 0.5])
    assert out.status == "unreachable" and "tool IK" in out.message and out.record is None
    goal = np.asarray(v.driver.task_point(v.robot, v.setup.goal, None))
    out = v.release_target(goal + [0.0, 0.01, 0.0])
    assert out.goal is not None and out.goal.shape == (7,)
    assert out.record["robot"] == "arm" and out.record["iterations"] <= 5
    assert out.status == "no path" and v.motion is shown
    assert v._verdict.content.startswith("**no path**")


def test_a_fixed_base_path_file_opens_and_executes_through_the_driver(arm_viewer, tmp_path):
    """A path file of the task's robot opens: executed by its driver toward the file's target
    (world frame), the target moved there."""
    from robots.path_file import PlannedPath, write_path

    v = arm_viewer
    q = np.asarray(v.chart_trajectories[-1])[::20]  # the outer loop: its chords clear the obstacle
    target = tuple(float(c) for c in v.driver.task_point(v.robot, q[-1], None))
    f = write_path(tmp_path / "demo.json", PlannedPath(
        v.driver.planning_joints, q, task="carry", target=target))  # fmt: skip
    m = v.open_path(f)
    assert m.label == "plan demo.json" and len(m.path) == len(q) and m.duration > 0
    assert m.valid, m.verdict()
    assert m.result["task_error_mm"] < 5.0  # the servos end near the target
    np.testing.assert_allclose(v.target.position, target, atol=1e-6)
    assert "Task-space error" in v._verdict.content


def test_loading_another_robots_task_switches_the_page_to_that_robot(arm_viewer, cache):
    """A viewer started on the default robot shows a fixed-base task's robot once it loads
    it: its geoms, its evaluator, its camera, its first demonstration."""
    with Viewer(None, ViewerConfig(port=0, cache_dir=str(cache), lsml=ARM_LSML)) as v:
        assert v.driver.name != "arm" and not v.fixed_base
        v.load("carry")  # the manifold arm_viewer trained, from the cache
        assert v.driver.name == "arm" and v.geoms.robot is v.robot is not arm_viewer.robot
        assert len(v.geoms.bodies) == v.robot.model.nbody
        assert type(v._evaluator) is type(arm_viewer._evaluator)
        assert v.server.initial_camera.look_at == pytest.approx(v.driver.camera[0])
        assert v.motion.label == "carry: the original demonstration, executed" and v.motion.valid


@pytest.mark.slow
@needs_browser
def test_the_page_draws_a_fixed_base_robot_and_plans_on_release(cache):
    """Chromium draws the carry task (not blank), the timeline moves the robot, and a release
    near the goal plans, executes through the driver and shows the new motion. Set
    MRRT_VIEWER_ARM_SCREENSHOT to keep the screenshot (docs/viewer_arm.png)."""
    cfg = ViewerConfig(port=0, cache_dir=str(cache), lsml=ARM_LSML,
                       settings=PlannerSettings(max_iterations=400))  # fmt: skip
    with Viewer("carry", cfg) as v, HeadlessBrowser(1280, 800) as b:
        b.open(v.url)
        b.dismiss_notifications()
        v.set_time(0.0)
        a = b.settled_screenshot()
        scene = _scene(a)
        non_white = (scene.min(-1) < 235).mean()
        assert non_white > 0.02 and scene.std() > 10, f"blank page: {non_white:.3%} drawn"
        v.set_time(0.6 * v.motion.duration)
        c = b.settled_screenshot()
        moved = (np.abs(_scene(c) - scene).max(-1) > 30).sum()
        assert moved > 300, f"only {moved} pixels changed between two times"
        goal = np.asarray(v.driver.task_point(v.robot, v.setup.goal, None))
        out = v.release_target(goal + [0.0, 0.01, 0.0])
        assert out.status == "executed", out.message
        assert v.motion.result is out.execution and v.motion.label.startswith("mRRT")
        assert out.record["tree_size"] > 1 and out.record["robot"] == "arm"
        v.set_time(0.5 * v.motion.duration)
        b.dismiss_notifications()
        final = b.settled_screenshot()
        assert (np.abs(_scene(final) - _scene(c)).max(-1) > 30).sum() > 200
        if os.environ.get("MRRT_VIEWER_ARM_SCREENSHOT"):
            import imageio.v3 as iio

            iio.imwrite(os.environ["MRRT_VIEWER_ARM_SCREENSHOT"], final)

