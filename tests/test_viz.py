"""Tests of :mod:`motionforce.viz`: server lifecycle and binding, scene contents, replays,
standalone HTML and the live view's rate limit.

Scene contents are checked on the meshcat commands themselves: a small ZeroMQ REP server in
a thread (:class:`Recorder`) stands in for meshcat's server, so every ``set_object``,
``set_transform``, ``set_property`` and ``set_animation`` a scene sends is recorded with its
path. The server tests start the real child process and check it with sockets and
``psutil``.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import meshcat
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
import zmq

from motionforce import (
    ConstraintForce,
    Gains,
    JointFunction,
    MotionForceController,
    Robot,
    Simulator,
    planar_arm_urdf,
)
from motionforce.constraints import (
    Circle,
    Cylinder,
    FlatFaceOnPlane,
    FunctionConstraint,
    Moving,
    Oscillation,
    Plane,
    Sphere,
    Stack,
)
from motionforce.errors import MotionForceError, RobotModelError, ShapeError
from motionforce.viz import (
    DEFAULT_NEWTONS_PER_METRE,
    LiveView,
    MeshcatServer,
    Scene,
    VisualizationError,
    arrow_pose,
    force_vector,
    frame_rows,
    replay,
    sample_zero_set,
    surface_parts,
    write_replay_html,
)
from motionforce.viz.arrows import ArrowStyle
from motionforce.viz.server import MeshcatServerError, close_all_servers

psutil = pytest.importorskip("psutil")

ROOT = Path(__file__).resolve().parents[1]
PLANAR_2DOF = ROOT / "urdf" / "planar_2dof.urdf"
SERVER_MODULE = "motionforce.viz._server_main"


# ---------------------------------------------------------------------- helpers
class Recorder:
    """A stand-in for meshcat's ZeroMQ server that records every command it receives."""

    def __init__(self) -> None:
        self._ctx = zmq.Context.instance()
        self._sock = self._ctx.socket(zmq.REP)
        port = self._sock.bind_to_random_port("tcp://127.0.0.1")
        self.url = f"tcp://127.0.0.1:{port}"
        self.commands: list[tuple[str, str, dict[str, Any]]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        poller = zmq.Poller()
        poller.register(self._sock, zmq.POLLIN)
        while not self._stop.is_set():
            if not poller.poll(50):
                continue
            frames = self._sock.recv_multipart()
            cmd = frames[0].decode()
            if cmd == "url":
                self._sock.send(b"http://127.0.0.1:1/static/")
            elif cmd == "get_scene":
                self._sock.send(b"<html></html>")
            else:
                data = umsgpack.unpackb(frames[2]) if len(frames) == 3 else {}
                self.commands.append((cmd, frames[1].decode() if len(frames) > 1 else "", data))
                self._sock.send(b"ok")
        self._sock.close(linger=0)

    def visualizer(self) -> Any:
        with contextlib.redirect_stdout(None):
            return meshcat.Visualizer(zmq_url=self.url)

    def paths(self, cmd: str) -> set[str]:
        return {path for c, path, _ in self.commands if c == cmd}

    def last(self, cmd: str, path: str) -> dict[str, Any]:
        for c, p, data in reversed(self.commands):
            if c == cmd and p == path:
                return data
        raise AssertionError(f"no {cmd} on {path}")

    def close(self) -> None:
        self._stop.set()
        self._thread.join(2.0)


@pytest.fixture
def recorder() -> Iterator[Recorder]:
    rec = Recorder()
    yield rec
    rec.close()


@pytest.fixture(scope="module")
def planar() -> Robot:
    return Robot.from_urdf(str(PLANAR_2DOF), "ee", workspace="xy", gravity=(0, -9.81, 0))


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.from_example("panda", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])


def _server_children(pid: int) -> list[Any]:
    """Live meshcat server processes started by process ``pid``."""
    try:
        children = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    out = []
    for child in children:
        with contextlib.suppress(psutil.Error):
            if SERVER_MODULE in " ".join(child.cmdline()) and child.status() != "zombie":
                out.append(child)
    return out


def _gone(pid: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def _non_loopback_ipv4() -> str | None:
    for addrs in psutil.net_if_addrs().values():
        for a in addrs:
            if a.family == socket.AF_INET and not a.address.startswith("127."):
                return str(a.address)
    return None


def _connects(host: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(1.0)
        try:
            s.connect((host, port))
        except OSError:
            return False
    return True


def _paper_like_log(planar: Robot, t_final: float = 0.3) -> Any:
    """A short run of the paper's task (Section 5) on the circle of radius 1 m."""

    def ref(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y, yd, ydd = 0.5 * np.sin(t), 0.5 * np.cos(t), -0.5 * np.sin(t)
        q1 = np.pi / 3 + np.arcsin(y)
        q1d = yd / np.cos(q1 - np.pi / 3)
        q1dd = (ydd + np.sin(q1 - np.pi / 3) * q1d**2) / np.cos(q1 - np.pi / 3)
        return np.array([q1, -2 * np.pi / 3]), np.array([q1d, 0.0]), np.array([q1dd, 0.0])

    from motionforce import WrenchFunction

    force = WrenchFunction(lambda M, t: 5.0 * (1 + M.translation[1] ** 2) * M.translation[:2])
    ctrl = MotionForceController(
        planar,
        Circle(radius=1.0),
        JointFunction(ref, 2),
        force,
        Gains.from_poles([-5, -5, -5], kf=0.5),
        partition=["joint2"],
    )
    q0, v0, _ = ref(0.0)
    return Simulator(ctrl, dt=2e-3).run(q0, v0, t_final)


# ---------------------------------------------------------------------- server
def test_server_listens_on_loopback_only() -> None:
    """The web port answers on 127.0.0.1 and refuses a non-loopback address of this host."""
    other = _non_loopback_ipv4()
    with MeshcatServer() as server:
        assert server.running
        assert server.web_url == f"http://127.0.0.1:{server.port}/static/"
        assert _connects("127.0.0.1", server.port)
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        assert _connects("127.0.0.1", zmq_port)
        if other is None:
            pytest.skip("this machine has no non-loopback IPv4 address to test against")
        assert not _connects(other, server.port), f"web port reachable on {other}"
        assert not _connects(other, zmq_port), f"command port reachable on {other}"


def test_server_host_option_exposes_the_web_port_only() -> None:
    other = _non_loopback_ipv4()
    if other is None:
        pytest.skip("this machine has no non-loopback IPv4 address to test against")
    with MeshcatServer(host="0.0.0.0") as server:
        assert _connects(other, server.port)
        assert not _connects(other, int(server.zmq_url.rsplit(":", 1)[1]))


def test_close_stops_the_process_and_is_idempotent(tmp_path: Path) -> None:
    log_file = tmp_path / "meshcat.log"
    server = MeshcatServer(log_file=log_file)
    pid = server.pid
    assert _server_children(os.getpid())
    vis = server.visualizer()
    vis["probe"].set_object(meshcat.geometry.Box([0.1, 0.1, 0.1]))
    server.close()
    server.close()
    assert not server.running
    with pytest.raises(zmq.ZMQError):  # its clients fail fast instead of blocking
        vis["probe"].delete()
    assert _gone(pid)
    assert not [p for p in _server_children(os.getpid()) if p.pid == pid]
    assert log_file.exists()
    assert "closed" in repr(server)
    with pytest.raises(MeshcatServerError, match="closed"):
        server.visualizer()


def test_close_all_servers() -> None:
    server = MeshcatServer()
    close_all_servers()
    assert _gone(server.pid) and not server.running


def test_start_failure_is_a_clear_error(tmp_path: Path) -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with pytest.raises(MeshcatServerError, match="exited") as info:
            MeshcatServer(port=port, log_file=tmp_path / "log.txt")
    assert isinstance(info.value, MotionForceError)
    assert "log.txt" in str(info.value)
    assert not _server_children(os.getpid())


_CHILD = textwrap.dedent(
    """
    import sys, time
    from motionforce.viz import MeshcatServer
    server = MeshcatServer()
    print(server.pid, flush=True)
    if sys.argv[1] == "sleep":
        time.sleep(60)
    """
)


@pytest.mark.parametrize("how", ["exit", "kill"])
def test_no_server_left_when_the_parent_ends(how: str) -> None:
    """atexit closes it on a normal exit; the child exits by itself if the parent is killed."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD, "exit" if how == "exit" else "sleep"],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    pid = int(proc.stdout.readline())
    if how == "kill":
        proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    proc.stdout.close()
    assert _gone(pid, timeout=5.0), f"meshcat server {pid} outlived its parent ({how})"


_CHILD_TMP = textwrap.dedent(
    """
    import time
    from motionforce.viz import MeshcatServer
    server = MeshcatServer()
    print(server.pid, server.tmpdir, flush=True)
    time.sleep(60)
    """
)


def test_temporary_folder_is_removed_on_close_and_on_an_exception() -> None:
    server = MeshcatServer()
    folder = Path(server.tmpdir)
    assert folder.is_dir() and folder.name.startswith("motionforce-meshcat-")
    server.close()
    assert not folder.exists()
    with pytest.raises(RuntimeError, match="boom"), MeshcatServer() as inner:
        folder = Path(inner.tmpdir)
        raise RuntimeError("boom")
    assert not folder.exists()


def test_temporary_folder_is_removed_when_the_parent_is_killed() -> None:
    proc = subprocess.Popen([sys.executable, "-c", _CHILD_TMP], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    pid_text, folder_text = proc.stdout.readline().split()
    folder = Path(folder_text)
    assert folder.is_dir()
    proc.send_signal(signal.SIGKILL)  # no atexit, no finalizer in the parent
    proc.wait(30)
    proc.stdout.close()
    assert _gone(int(pid_text), timeout=5.0)
    deadline = time.monotonic() + 5.0
    while folder.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not folder.exists(), f"{folder} outlived its killed parent"


def test_stale_folders_of_dead_processes_are_removed_at_the_next_start(tmp_path: Path) -> None:
    from motionforce.viz.server import remove_stale_folders

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait(30)  # a pid that no longer exists
    stale = tmp_path / "motionforce-meshcat-stale"
    stale.mkdir()
    (stale / "owner.json").write_text(json.dumps({"parent": dead.pid, "server": dead.pid}))
    live = tmp_path / "motionforce-meshcat-live"
    live.mkdir()
    (live / "owner.json").write_text(json.dumps({"parent": os.getpid(), "server": dead.pid}))
    assert remove_stale_folders(tmp_path) == [str(stale)]
    assert not stale.exists() and live.exists()


# ---------------------------------------------------------------------- surfaces
def test_surface_parts_of_each_constraint() -> None:
    points = np.array([[0.4, 0.4, 0.3], [0.5, 0.5, 0.3]])
    wall = FunctionConstraint(lambda M, t: [0.6 - M.translation[1]], 1, stationary=True)
    moving = Moving(Plane((0, 0, 0.3), (0, 0, 1)), Oscillation((0, 0, 1), 0.05, 2.0))
    cases = {
        "plane": (Plane((0, 0, 0.3), (0, 0, 1)), ["plane"]),
        "sphere": (Sphere((0, 0, 0), 0.5), ["sphere"]),
        "cylinder": (Cylinder((0, 0, 0), (0, 0, 1), 0.5), ["cylinder"]),
        "circle": (Circle(radius=0.5), ["circle"]),
        "stack": (
            Stack(Plane((0, 0, 0.3), (0, 0, 1)), Sphere((0, 0, 0), 0.5)),
            ["plane", "sphere"],
        ),
        "flat face": (FlatFaceOnPlane((0, 0, 0.3), (0, 0, 1)), ["plane"]),
        "moving": (moving, ["plane"]),
        "function": (wall, ["sampled"]),
    }
    for label, (constraint, kinds) in cases.items():
        parts = surface_parts(constraint, points=points)
        assert [p.kind for p in parts] == kinds, label
        assert len({p.name for p in parts}) == len(parts), label
        assert all(p.is_moving == (label == "moving") for p in parts), label
    plane = surface_parts(cases["plane"][0], points=points)[0]
    top = plane.placement(0.0)
    assert np.allclose(top[:3, 2], (0, 0, 1))
    assert top[2, 3] < 0.3  # the box's top face is the plane
    moved = surface_parts(moving, points=points)[0]
    lift = moved.placement(np.pi / 4)[2, 3] - moved.placement(0.0)[2, 3]
    assert lift == pytest.approx(0.05)  # 0.05 sin(2 t) at t = pi/4


def test_sampled_zero_set_lies_on_the_surface() -> None:
    """Every vertex of a sampled sphere cap and a wavy wall satisfies h = 0."""

    def sphere(p: np.ndarray) -> float:
        return float(np.linalg.norm(p - np.array([0.1, 0.0, 0.2])) - 0.5)

    anchors = np.array([[0.1, 0.0, 0.7], [0.2, 0.1, 0.2 + np.sqrt(0.25 - 0.02)]])
    mesh = sample_zero_set(sphere, anchors, resolution=15)
    assert mesh is not None
    V, F = mesh
    assert len(F) > 100
    assert max(abs(sphere(v)) for v in V) < 1e-8

    def wall(p: np.ndarray) -> float:
        return float(0.75 + 0.05 * np.sin(8.0 * p[0]) - p[1])

    path = np.column_stack([np.linspace(0.6, 0.8, 20), np.zeros(20), np.zeros(20)])
    path[:, 1] = 0.75 + 0.05 * np.sin(8.0 * path[:, 0])
    mesh = sample_zero_set(wall, path, resolution=21)
    assert mesh is not None
    V, F = mesh
    assert max(abs(wall(v)) for v in V) < 1e-8
    assert len(V) == 21 * 21  # a graph over the grid plane: every node converges


def test_sampled_zero_set_without_solution_returns_none() -> None:
    assert sample_zero_set(lambda p: 1.0 + float(p @ p), np.zeros((1, 3))) is None


def test_sampled_surface_needs_anchor_points() -> None:
    wall = FunctionConstraint(lambda M, t: [0.6 - M.translation[1]], 1, stationary=True)
    with pytest.raises(MotionForceError, match="points="):
        surface_parts(wall)


# ---------------------------------------------------------------------- arrows
def test_arrow_pose_tip_length_and_direction() -> None:
    style = ArrowStyle.measured(0.01)
    tip = np.array([0.3, 0.2, 0.1])
    force = np.array([0.0, 0.0, -10.0])
    pose = arrow_pose(tip, force, style, newtons_per_metre=20.0)
    assert pose.visible
    length = pose.shaft + pose.head * style.head_length
    assert length == pytest.approx(10.0 / 20.0)
    axis = pose.group[:3, 1]
    assert np.allclose(axis, (0, 0, -1))
    assert np.allclose(pose.group[:3, 3] + length * axis, tip)  # the tip is at the contact
    short = arrow_pose(tip, [0.0, 0.0, 0.5], style, newtons_per_metre=20.0)
    assert short.shaft == pytest.approx(0.0) and 0 < short.head < 1
    assert not arrow_pose(tip, np.zeros(3), style).visible
    assert DEFAULT_NEWTONS_PER_METRE == 20.0


def test_force_vector_from_workspace_wrench() -> None:
    assert np.allclose(force_vector([1.0, 2.0], ("x", "y")), (1, 2, 0))
    assert np.allclose(force_vector([1.0, 2.0, 3.0], ("x", "z", "rz")), (1, 0, 2))
    with pytest.raises(ShapeError, match="workspace"):
        force_vector([1.0, 2.0, 3.0], ("x", "y"))


# ---------------------------------------------------------------------- scene
def test_scene_node_names(recorder: Recorder, planar: Robot) -> None:
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), q=[1.0, -2.0])
    objects = recorder.paths("set_object")
    base = "/meshcat/motionforce"
    assert {f"{base}/robot/visuals/link1_0", f"{base}/robot/visuals/link2_0"} <= objects
    assert f"{base}/surface/circle_0" in objects
    for name in ("measured", "desired"):
        assert {f"{base}/arrows/{name}/shaft", f"{base}/arrows/{name}/head"} <= objects
    paths = scene.node_paths
    assert set(paths["robot"]) == {f"{base}/robot/visuals/link1_0", f"{base}/robot/visuals/link2_0"}
    assert paths["surface"] == [f"{base}/surface/circle_0"]
    # colours of the legend: measured red, desired green (translucent)
    shaft = recorder.last("set_object", f"{base}/arrows/measured/shaft")["object"]
    assert shaft["materials"][0]["color"] == 0xFF0000
    sleeve = recorder.last("set_object", f"{base}/arrows/desired/shaft")["object"]
    assert sleeve["materials"][0]["color"] == 0x00DD00
    assert sleeve["materials"][0]["opacity"] < 1
    scene.set_trail(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]))
    assert f"{base}/trail/line" in recorder.paths("set_object")
    line = recorder.last("set_object", f"{base}/trail/line")["object"]
    assert line["object"]["type"] == "Line"
    assert scene.server is None
    scene.close()  # a viewer given to the scene stays open


def test_scene_display_moves_robot_and_arrows(recorder: Recorder, planar: Robot) -> None:
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), camera=None)
    q = np.array([np.pi / 3, -2 * np.pi / 3])
    recorder.commands.clear()
    scene.display(q, 0.0, wrench=[5.0, 0.0], wrench_desired=[5.0, 0.0])
    base = "/meshcat/motionforce"
    link2 = recorder.last("set_transform", f"{base}/robot/visuals/link2_0")["matrix"]
    model = planar.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    obj = planar.geometry_model("visual").geometryObjects[1]
    expected = (data.oMi[obj.parentJoint] * obj.placement).homogeneous
    assert np.allclose(np.reshape(link2, (4, 4)).T, expected)
    group = np.reshape(
        recorder.last("set_transform", f"{base}/arrows/measured")["matrix"], (4, 4)
    ).T
    tip = scene.end_effector_position(q)
    assert np.allclose(tip, (1.0, 0.0, 0.0), atol=1e-12)
    assert np.allclose(group[:3, 1], (1, 0, 0))  # along +x, the force ON the circle
    assert np.allclose(group[:3, 3], tip - 5.0 / DEFAULT_NEWTONS_PER_METRE * np.array([1, 0, 0]))


def test_scene_camera_and_background(recorder: Recorder, planar: Robot) -> None:
    scene = Scene(planar, None, viewer=recorder.visualizer(), camera=None)
    scene.set_camera((1.0, 2.0, 3.0))
    pos = recorder.last("set_property", "/Cameras/default/rotated/<object>")
    assert pos["property"] == "position" and pos["value"] == [1.0, 3.0, -2.0]  # [x, z, -y]
    scene.set_camera((1.0, 2.0, 3.0), target=(0.5, 0.0, 0.0))
    pos = recorder.last("set_property", "/Cameras/default/rotated/<object>")
    assert pos["value"] == [0.5, 3.0, -2.0]
    root = np.reshape(recorder.last("set_transform", "/meshcat/motionforce")["matrix"], (4, 4)).T
    assert np.allclose(root[:3, 3], (-0.5, 0, 0))
    scene.set_background()
    scene.show_grid(False)
    scene.show_axes(False)
    assert recorder.last("set_property", "/Background")["value"] == [0.0, 0.0, 0.0]
    assert recorder.last("set_property", "/Grid")["value"] is False


def test_scene_errors(recorder: Recorder, planar: Robot) -> None:
    with pytest.raises(RobotModelError, match="geometry"):
        Scene(planar, None, geometry="mesh", viewer=recorder.visualizer())
    bare = Robot.from_model(planar.model, "ee", workspace="xy")
    with pytest.raises(RobotModelError, match="no URDF"):
        Scene(bare, None, viewer=recorder.visualizer())
    with pytest.raises(VisualizationError, match=r"viewer must be .*got str.*Pass None to start"):
        Scene(planar, None, viewer="tcp://127.0.0.1:1")
    with pytest.raises(VisualizationError, match=r"newtons_per_metre must be > 0.*=20\.0"):
        Scene(planar, None, viewer=recorder.visualizer(), newtons_per_metre=0.0)
    with pytest.raises(VisualizationError, match=r"newtons_per_metre must be a real.*'x'"):
        Scene(planar, None, viewer=recorder.visualizer(), newtons_per_metre="x")  # type: ignore[arg-type]
    with pytest.raises(VisualizationError, match=r"camera must be .*got 'top'.*camera=\("):
        Scene(planar, None, viewer=recorder.visualizer(), camera="top")
    scene = Scene(planar, None, viewer=recorder.visualizer())
    with pytest.raises(ShapeError):
        scene.display([0.0, 0.0], wrench=[1.0, 2.0, 3.0])


def test_scene_owns_and_closes_its_server(planar: Robot) -> None:
    with Scene(planar, Circle(radius=1.0)) as scene:
        assert scene.server is not None and scene.server.running
        assert scene.url.startswith("http://127.0.0.1:")
        pid = scene.server.pid
    assert _gone(pid)


# ---------------------------------------------------------------------- replay
def test_frame_rows() -> None:
    t = np.arange(0, 1.0001, 0.002)
    rows, times = frame_rows(t, fps=10.0)
    assert rows[0] == 0 and rows[-1] == t.size - 1
    assert np.allclose(np.diff(times), 0.1)
    _, times2 = frame_rows(t, fps=10.0, speed=2.0)
    assert times2[-1] == pytest.approx(0.5)
    with pytest.raises(VisualizationError):
        frame_rows(t, fps=0.0)


def test_replay_animation_tracks(recorder: Recorder, planar: Robot) -> None:
    log = _paper_like_log(planar)
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), points=log.position)
    anim = replay(log, scene, fps=20.0, trail_segments=5)
    clips = {path.lower(): clip for path, clip in anim.clips.items()}
    base = "/meshcat/motionforce"
    for node in (
        f"{base}/robot/visuals/link1_0",
        f"{base}/robot/visuals/link2_0",
        f"{base}/arrows/measured",
        f"{base}/arrows/desired/shaft",
    ):
        assert node in clips, node
    segments = [p for p in clips if p.startswith(f"{base}/trail/segments/")]
    assert len(segments) == 5
    link2 = clips[f"{base}/robot/visuals/link2_0"].tracks["position"]
    assert len(link2.frames) == len(frame_rows(log.t, 20.0)[0])
    assert link2.frames[-1] / 20.0 == pytest.approx(log.t[-1] - log.t[0])
    sent = [d for c, _, d in recorder.commands if c == "set_animation"]
    assert len(sent) == 1 and sent[0]["options"]["play"] is False
    three = Robot.from_urdf(planar_arm_urdf(3), "ee", workspace="xy")
    with pytest.raises(ShapeError, match="nq"):
        replay(log, Scene(three, None, viewer=recorder.visualizer()))


def test_replay_moves_a_moving_surface(recorder: Recorder, panda: Robot) -> None:
    q0 = panda.q_ref
    p0 = panda.state_at(q0).position
    table = Moving(Plane(p0, (0, 0, 1)), Oscillation((0, 0, 1), 0.03, 2 * np.pi))
    ctrl = MotionForceController(
        panda,
        table,
        JointFunction(lambda t: (q0, np.zeros(7), np.zeros(7)), 7),
        ConstraintForce(10.0),
        Gains.from_poles([-10, -10, -10], kf=0.5),
    )
    q = ctrl.manifold.solve(q0, 0.0)
    v0 = ctrl.manifold.evaluate(panda.state_at(q), 0.0).gbar
    log = Simulator(ctrl, dt=5e-3).run(q, v0, 0.5)
    scene = Scene(
        panda, table, geometry="collision", viewer=recorder.visualizer(), points=log.position
    )
    anim = replay(log, scene, fps=10.0)
    track = {p.lower(): c for p, c in anim.clips.items()}["/meshcat/motionforce/surface/plane_0"]
    position = track.tracks["position"]
    z = np.array(position.values)[:, 2]
    t = np.array(position.frames) / 10.0
    assert t[-1] == pytest.approx(0.5)
    assert np.allclose(z - z[0], 0.03 * np.sin(2 * np.pi * t), atol=1e-12)


def _html_commands(html: str) -> list[dict[str, Any]]:
    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_write_replay_html_is_standalone(tmp_path: Path, planar: Robot) -> None:
    log = _paper_like_log(planar)
    path = write_replay_html(planar, Circle(radius=1.0), log, tmp_path / "out" / "replay.html")
    html = path.read_text()
    assert "MeshCat.Viewer" in html and "http://" not in html.split("<script>")[0]
    cmds = _html_commands(html)
    objects = {c["path"] for c in cmds if c["type"] == "set_object"}
    base = "/meshcat/motionforce"
    assert {f"{base}/robot/visuals/link1_0", f"{base}/surface/circle_0"} <= objects
    assert f"{base}/arrows/measured/shaft" in objects
    assert any(p.startswith(f"{base}/trail/segments/") for p in objects)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1 and anims[0]["options"]["play"] is False
    assert not _server_children(os.getpid())
    with Scene(planar, Circle(radius=1.0)) as scene:
        with pytest.raises(VisualizationError, match="different constraint"):
            write_replay_html(scene, Circle(radius=2.0), log, tmp_path / "y.html")
    with pytest.raises(VisualizationError, match="Scene or a Robot"):
        write_replay_html("robot", None, log, tmp_path / "x.html")  # type: ignore[arg-type]


# ---------------------------------------------------------------------- live view
class _FakeClock:
    """A wall clock that reads the times it is given (s)."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_live_view_sends_at_most_once_per_period(recorder: Recorder, planar: Robot) -> None:
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), camera=None)
    clock = _FakeClock()
    # times in binary fractions of a second, so that the sums are exact
    live = LiveView(scene, rate_hz=16.0, clock=clock)  # one send per 62.5 ms at most
    q = np.array([np.pi / 3, -2 * np.pi / 3])
    sent = []
    for i in range(257):  # 1024 Hz for 0.25 s
        clock.now = i / 1024
        if live.update(0.0, q, [5.0, 0.0], [5.0, 0.0]):
            sent.append(i)
    # the first call, then the first call at or after 62.5 ms past the previous send
    assert sent == [0, 64, 128, 192, 256]
    assert live.sends == 5
    assert not live.flush()  # the last call was sent: nothing pending
    clock.now = 0.26
    assert not live.update(0.0, q)  # skipped (10 ms after the last send) ...
    assert live.flush() and not live.flush()  # ... and sent by flush, once
    assert live.sends == 6
    clock.now = 0.32  # 60 ms after the flush: the flush restarted the period
    assert not live.update(0.0, q)
    clock.now = 0.33
    assert live.update(0.0, q)
    assert "/meshcat/motionforce/trail/line" in recorder.paths("set_object")


def test_live_view_skips_irregular_calls_inside_a_period(recorder: Recorder, planar: Robot) -> None:
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), camera=None)
    clock = _FakeClock()
    live = LiveView(scene, rate_hz=10.0, clock=clock)  # 100 ms period
    q = np.array([0.1, 0.2])
    times = [0.0, 0.03, 0.099, 0.1, 0.15, 0.25, 0.2501, 0.7]
    sent = []
    for t in times:
        clock.now = t
        sent.append(live.update(t, q))
    assert sent == [True, False, False, True, False, True, False, True]


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"rate_hz": 0.0}, r"rate_hz must be > 0 .*got 0\.0.*rate_hz=30\.0"),
        ({"rate_hz": "fast"}, r"rate_hz must be a real number.*'fast'.*rate_hz=30\.0"),
        ({"rate_hz": float("nan")}, r"rate_hz must be a finite number.*nan"),
        ({"max_trail_points": 1}, r"max_trail_points must be an integer >= 2.*got 1.*=2000"),
        ({"max_trail_points": 2.5}, r"max_trail_points must be an integer.*type float"),
        ({"clock": 1.0}, r"clock must be a function.*1\.0.*clock=time\.perf_counter"),
    ],
)
def test_live_view_rejects_a_bad_option(
    recorder: Recorder, planar: Robot, options: dict[str, Any], match: str
) -> None:
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), camera=None)
    with pytest.raises(VisualizationError, match=match):
        LiveView(scene, **options)


def test_live_view_reset_trail(recorder: Recorder, planar: Robot) -> None:
    scene = Scene(planar, Circle(radius=1.0), viewer=recorder.visualizer(), camera=None)
    clock = _FakeClock()
    live = LiveView(scene, rate_hz=20.0, clock=clock)
    for i in range(3):
        clock.now = 0.1 * i
        live.update(0.0, np.array([0.1 * i, 0.2]))
    line = "/meshcat/motionforce/trail/line"

    def drawn() -> int:
        return sum(1 for c, p, _ in recorder.commands if c == "set_object" and p == line)

    live.reset_trail()
    assert "/meshcat/motionforce/trail" in recorder.paths("delete")
    before = drawn()
    clock.now = 1.0
    assert live.update(0.0, np.array([0.5, 0.2]))
    assert drawn() == before  # one point after the reset: no line yet
    clock.now = 1.1
    assert live.update(0.0, np.array([0.6, 0.2]))
    assert drawn() == before + 1


@pytest.mark.parametrize(
    ("fps", "speed", "match"),
    [
        (0.0, 1.0, r"fps must be > 0 \(animation frames per second\), got 0\.0.*fps=30\.0"),
        ("30", 1.0, r"fps must be a real number.*'30'.*type str"),
        (30.0, -1.0, r"speed must be > 0 .*got -1\.0.*speed=1\.0"),
    ],
)
def test_frame_rows_errors_name_the_value_and_the_fix(fps: Any, speed: Any, match: str) -> None:
    with pytest.raises(VisualizationError, match=match):
        frame_rows(np.linspace(0.0, 1.0, 11), fps, speed)


def test_frame_rows_of_an_empty_log_says_what_to_do() -> None:
    with pytest.raises(ShapeError, match=r"log is empty .*at least one step"):
        frame_rows(np.zeros(0), 30.0)


def test_sample_zero_set_errors_name_the_value_and_the_fix() -> None:
    def plane(p: np.ndarray) -> float:
        return float(p[2])

    with pytest.raises(VisualizationError, match=r"resolution must be an integer >= 2.*got 1\."):
        sample_zero_set(plane, np.zeros((1, 3)), resolution=1)
    with pytest.raises(VisualizationError, match=r"resolution must be an integer.*type str"):
        sample_zero_set(plane, np.zeros((1, 3)), resolution="9")  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match=r"at least one anchor point, got none\. Pass points"):
        sample_zero_set(plane, np.zeros((0, 3)))


# ---------------------------------------------------------------------- captions (issue 14)
def test_replay_captions_must_be_increasing_pairs(tmp_path: Path, planar: Robot) -> None:
    log = _paper_like_log(planar, 0.1)
    with pytest.raises(VisualizationError, match="increasing"):
        write_replay_html(planar, Circle(radius=1.0), log, tmp_path / "d.html",
                          captions=[(0.1, "b"), (0.0, "a")])  # fmt: skip
    with pytest.raises(VisualizationError, match="pairs"):
        write_replay_html(planar, Circle(radius=1.0), log, tmp_path / "e.html",
                          captions=["approach"])  # type: ignore[list-item]  # fmt: skip
