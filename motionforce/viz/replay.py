"""Replays of a :class:`~motionforce.SimulationLog`: a meshcat animation, a standalone HTML.

:func:`replay` turns a log into a ``meshcat.animation.Animation`` on a :class:`Scene`:
robot joints (each geometry node's placement), both force arrows (``log.wrench`` red,
``log.wrench_desired`` green, at ``log.position``; legend in :mod:`motionforce.viz.arrows`),
moving surfaces (``motion.placement(t)``) and a growing trail (the path split into
segments that appear as the end-effector passes them; before playing, the whole path is
visible). Animation time is ``(log.t - log.t[0]) / speed`` seconds.

:func:`write_replay_html` writes ONE self-contained HTML file (meshcat's ``static_html``:
the three.js viewer, the scene and the animation; it needs no server or network). In the
page, ``viewer.animator.play()``, ``pause()`` and ``seek(seconds)`` (after a first
``play()``) drive the animation; the "Animations" panel of the controls does the same.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from html import escape
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from meshcat.animation import Animation

from .._validation import FloatArray, as_positive
from ..constraints.base import Constraint
from ..errors import ShapeError
from ..robot import Robot
from .scene import ROOT, TRAIL_COLOR, Scene
from .server import MeshcatServer, VisualizationError

__all__ = ["ReplayLog", "frame_rows", "replay", "write_replay_html"]


class ReplayLog(Protocol):
    """What a replay reads from a log: a :class:`~motionforce.SimulationLog`, a
    :class:`~motionforce.task.TaskLog` (rows of ``t`` (s), ``q``, ``position`` (m),
    ``wrench`` and ``wrench_desired`` (ON the surface), and the ``workspace``)."""

    t: FloatArray
    q: FloatArray
    position: FloatArray
    wrench: FloatArray
    wrench_desired: FloatArray
    workspace: tuple[str, ...]


def frame_rows(t: Any, fps: float, speed: float = 1.0) -> tuple[FloatArray, FloatArray]:
    """Log rows shown at ``fps`` frames per second of animation, and their animation times.

    Returns:
        ``(rows, times)``: integer row indices (the last row is always included) and the
        animation times ``(t[rows] - t[0]) / speed`` (s).
    """
    ts = np.asarray(t, dtype=float).reshape(-1)
    if ts.size == 0:
        raise ShapeError(
            "the log is empty (no rows): nothing to replay. Replay the log of a run that "
            "took at least one step (Simulator.run with t_final > t0)."
        )
    fps = as_positive(
        fps, "fps", what="animation frames per second", example="30.0", error=VisualizationError
    )
    speed = as_positive(
        speed, "speed", what="simulated seconds per animation second", example="1.0",
        error=VisualizationError,
    )  # fmt: skip
    duration = (ts[-1] - ts[0]) / speed
    n = math.floor(duration * fps + 1e-9) + 1
    wanted = ts[0] + speed * np.arange(n) / fps
    rows = np.clip(np.searchsorted(ts, wanted - 1e-12), 0, ts.size - 1)
    rows = np.unique(np.append(rows, ts.size - 1))
    return rows, (ts[rows] - ts[0]) / speed


def _check_log(log: ReplayLog, scene: Scene) -> None:
    robot = scene.robot
    if log.q.ndim != 2 or log.q.shape[1] != robot.nq:
        raise ShapeError(
            f"log.q has shape {log.q.shape} but the scene's robot {robot.name!r} has "
            f"nq={robot.nq}; replay a log of this robot, or build the Scene with the robot "
            "that made the log."
        )
    if tuple(log.workspace) != tuple(robot.workspace):
        raise ShapeError(
            f"the log's workspace {tuple(log.workspace)} differs from the robot's "
            f"{tuple(robot.workspace)}; build the Scene with the robot (and workspace) that "
            "made the log."
        )


def replay(
    log: ReplayLog,
    scene: Scene,
    *,
    fps: float = 30.0,
    speed: float = 1.0,
    trail_segments: int = 60,
    play: bool = False,
    repetitions: int = 1,
) -> Animation:
    """Animate ``log`` on ``scene`` and send the animation to its viewer.

    Args:
        log: a simulation of ``scene.robot`` (a :class:`ReplayLog`).
        scene: the :class:`Scene` (its surface should be the log's constraint).
        fps: animation frames per second (rows are picked at ``speed / fps`` s of log time).
        speed: playback speed (2 plays twice as fast as real time).
        trail_segments: number of trail pieces that appear in turn (0: no trail).
        play: start playing on load (False: the page waits for ``viewer.animator.play()``).
        repetitions: how many times the animation plays.

    Returns:
        The ``meshcat.animation.Animation`` (already sent with ``set_animation``).

    Raises:
        ShapeError: a log of another robot, or an empty log.
        VisualizationError: ``fps`` or ``speed`` not positive.
    """
    _check_log(log, scene)
    rows, times = frame_rows(log.t, fps, speed)
    vis = scene.viewer
    anim = Animation(default_framerate=fps)
    moving = [p for p in scene.surface if p.is_moving]
    base = vis[ROOT]
    for row, tau in zip(rows, times, strict=True):
        frame_no = float(tau * fps)
        with anim.at_frame(vis, frame_no) as frame:
            for node, T in scene.geometry_placements(log.q[row]):
                frame[node].set_transform(T)
            poses = scene.arrow_poses(log.position[row], log.wrench[row], log.wrench_desired[row])
            for name, pose in poses.items():
                arrow = frame[f"{ROOT}/arrows/{name}"]
                arrow.set_transform(pose.group)
                arrow["shaft"].set_property(
                    "scale", "vector3", [1.0, pose.shaft_matrix()[1, 1], 1.0]
                )
                head = pose.head_matrix()
                arrow["head"].set_property("position", "vector3", [0.0, float(head[1, 3]), 0.0])
                arrow["head"].set_property("scale", "vector3", [1.0, float(head[1, 1]), 1.0])
            for part in moving:
                frame[f"{ROOT}/surface/{part.name}"].set_transform(
                    part.placement(float(log.t[row]))
                )
    if trail_segments > 0:
        _trail_segments(anim, vis, base, log, times, fps, speed, int(trail_segments))
    first = int(rows[0])
    scene.display(log.q[first], float(log.t[first]), log.wrench[first], log.wrench_desired[first])
    vis.set_animation(anim, play=play, repetitions=int(repetitions))
    return anim


def _trail_segments(
    anim: Animation,
    vis: Any,
    base: Any,
    log: ReplayLog,
    times: FloatArray,
    fps: float,
    speed: float,
    count: int,
) -> None:
    import meshcat.geometry as mg

    P = np.asarray(log.position, dtype=float)
    base["trail"].delete()
    if len(P) < 2:
        return
    bounds = np.unique(np.linspace(0, len(P) - 1, count + 1).round().astype(int))
    end_frame = float(times[-1] * fps)
    t0 = float(log.t[0])
    for k in range(len(bounds) - 1):
        a, b = int(bounds[k]), int(bounds[k + 1])
        seg = P[a : b + 1]
        if len(seg) < 2:
            continue
        path = f"{ROOT}/trail/segments/{k:03d}"
        line = mg.Line(
            mg.PointsGeometry(seg.T.astype(np.float32)),
            mg.LineBasicMaterial(color=TRAIL_COLOR, linewidth=2.0),
        )
        vis[path].set_object(line)
        appear = float((log.t[a] - t0) / speed * fps)
        with anim.at_frame(vis, 0.0) as frame:
            frame[path].set_property("visible", "boolean", appear <= 0.0)
        with anim.at_frame(vis, appear) as frame:
            frame[path].set_property("visible", "boolean", True)
        with anim.at_frame(vis, max(end_frame, appear)) as frame:
            frame[path].set_property("visible", "boolean", True)


def write_replay_html(
    scene_or_robot: Scene | Robot,
    constraint: Constraint | None,
    log: ReplayLog,
    path: str | os.PathLike[str],
    *,
    geometry: str = "visual",
    fps: float = 30.0,
    speed: float = 1.0,
    trail_segments: int = 60,
    captions: Sequence[tuple[float, str]] | None = None,
    **scene_options: Any,
) -> Path:
    """Write a standalone, playable HTML replay of ``log`` to ``path``.

    Args:
        scene_or_robot: a :class:`Scene` to animate (its viewer's whole scene is written),
            or a :class:`~motionforce.Robot`: a temporary loopback server and scene are
            made (with ``geometry`` and ``scene_options``, e.g. ``newtons_per_metre``) and
            closed.
        constraint: the surface to draw (with a Scene: None, or the scene's own).
        log: the simulation.
        path: the ``.html`` file to write (folders are created).
        geometry: ``"visual"`` or ``"collision"`` (lighter file), with a robot.
        fps, speed, trail_segments: as in :func:`replay`.
        captions: ``(t, text)`` pairs (t in s of log time, increasing), shown in a box at
            the top left of the page while the animation is past ``t``: for example the
            phases of a contact task (:meth:`motionforce.task.TaskLog.captions`). The
            whole list is also written in the page, as a timeline.

    Returns:
        The path written.

    Raises:
        VisualizationError: a Scene with a different constraint, or neither a Scene nor a
            Robot; and see :func:`replay`.
        RobotModelError: a robot without meshes (built from a bare model).
        ShapeError: see :func:`replay`.
    """
    out = Path(path)
    items = [] if captions is None else _caption_items(captions)
    if isinstance(scene_or_robot, Scene):
        scene = scene_or_robot
        if constraint is not None and constraint is not scene.constraint:
            raise VisualizationError(
                "write_replay_html got a Scene and a different constraint; pass "
                "constraint=None to use the scene's surface, or a Robot to build a new scene."
            )
        replay(log, scene, fps=fps, speed=speed, trail_segments=trail_segments)
        html = scene.static_html()
    elif isinstance(scene_or_robot, Robot):
        with MeshcatServer() as server:
            scene = Scene(
                scene_or_robot,
                constraint,
                geometry=geometry,
                viewer=server,
                points=log.position,
                times=log.t,
                trail=False,
                **scene_options,
            )
            replay(log, scene, fps=fps, speed=speed, trail_segments=trail_segments)
            html = scene.static_html()
    else:
        raise VisualizationError(
            f"write_replay_html needs a Scene or a Robot, got {type(scene_or_robot).__name__} "
            f"({scene_or_robot!r:.80}). Pass the Scene you replayed on, or the Robot of the log."
        )
    if items:
        html = _with_captions(html, items, float(log.t[0]), float(speed))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html, encoding="utf-8")
    return out


def _caption_items(captions: Sequence[tuple[float, str]]) -> list[tuple[float, str]]:
    """The checked ``(t, text)`` pairs of :func:`write_replay_html`."""
    items: list[tuple[float, str]] = []
    for entry in captions:
        try:
            t, text = entry
            t = float(t)
        except (TypeError, ValueError):
            raise VisualizationError(
                f"captions must be (t, text) pairs (t in s), got {entry!r}; e.g. "
                "[(0.0, 'phase: approach'), (1.0, 'phase: press')]."
            ) from None
        if not math.isfinite(t) or (items and t < items[-1][0]):
            raise VisualizationError(
                f"caption times must be finite and increasing, got {t!r} after "
                f"{items[-1][0] if items else None!r}."
            )
        items.append((t, str(text)))
    return items


def _with_captions(html: str, items: list[tuple[float, str]], t0: float, speed: float) -> str:
    """``html`` with a caption box that follows the animation time (see
    :func:`write_replay_html`)."""
    if not items:
        return html
    data = json.dumps([[(t - t0) / speed, text] for t, text in items]).replace("</", "<\\/")
    timeline = "".join(f"<li>{t:.3f} s: {escape(text)}</li>" for t, text in items)
    block = (
        '<div id="mf-caption" style="position:fixed;top:8px;left:8px;z-index:10;'
        "background:rgba(255,255,255,0.85);padding:4px 8px;font:14px sans-serif;"
        f'border-radius:4px">{escape(items[0][1])}</div>'
        f'<ol id="mf-timeline" style="display:none">{timeline}</ol>'
        "<script>(function(){var caps=" + data + ";"
        "function now(){try{var a=viewer.animator.actions;return a.length?a[0].time:0;}"
        "catch(e){return 0;}}"
        "function tick(){var t=now(),c=caps[0][1];for(var i=0;i<caps.length;i++)"
        "{if(caps[i][0]<=t+1e-9){c=caps[i][1];}}"
        "var el=document.getElementById('mf-caption');if(el&&el.textContent!==c)"
        "{el.textContent=c;}}"
        "setInterval(tick,50);})();</script>"
    )
    at = html.rfind("</body>")
    return html + block if at < 0 else html[:at] + block + html[at:]
