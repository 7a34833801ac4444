"""A meshcat scene of a robot, its contact surface, force arrows and end-effector trail.

Node layout (meshcat paths; ``ROOT`` stands for ``/meshcat/motionforce``, the constant
:data:`ROOT` being its part under meshcat's ``/meshcat``):

* ``ROOT/robot/visuals/<geometry name>``: the robot, drawn by Pinocchio's
  ``MeshcatVisualizer`` from ``robot.geometry_model(geometry)`` (``"visual"`` meshes, or the
  lighter ``"collision"`` geometry; either is put in the ``visuals`` group);
* ``ROOT/surface/<kind>_<i>``: the surface parts of :func:`~.surfaces.surface_parts`;
* ``ROOT/arrows/measured`` and ``ROOT/arrows/desired``: the contact force arrows
  (legend in :mod:`motionforce.viz.arrows`: measured solid red, desired translucent green,
  tip at the contact point, ``newtons_per_metre`` N per metre of arrow);
* ``ROOT/trail/line``: the end-effector path, a yellow line (``TRAIL_COLOR``)
  (:meth:`Scene.set_trail`); a replay splits it in ``ROOT/trail/segments/<k>``.

Positions are metres in the world frame; forces are the wrench the end-effector exerts ON
the surface, in workspace components (:mod:`motionforce.conventions`).
"""

from __future__ import annotations

from collections.abc import Sequence
from types import TracebackType
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import numpy.typing as npt
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from .._validation import FloatArray, as_positive, as_vector
from ..constraints.base import Constraint
from ..errors import RobotModelError, ShapeError
from ..robot import Robot
from .arrows import (
    DEFAULT_NEWTONS_PER_METRE,
    ArrowPose,
    ArrowStyle,
    arrow_pose,
    force_vector,
)
from .server import MeshcatServer, VisualizationError
from .surfaces import SurfacePart, surface_parts

__all__ = ["ROOT", "TRAIL_COLOR", "Scene"]

#: Root node of everything a :class:`Scene` draws (under meshcat's ``/meshcat``).
ROOT = "motionforce"
#: Colour of the end-effector trail (0xRRGGBB): yellow.
TRAIL_COLOR = 0xFFD700

_GEOMETRY_KINDS = ("visual", "collision")
_PLANAR_AXES = {"x", "y", "rz"}


def _reach(robot: Robot) -> float:
    """A length scale of the arm (m): the sum of its joint and end-effector offsets."""
    model = robot.model
    total = sum(
        float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(1, model.njoints)
    )
    total += float(np.linalg.norm(model.frames[robot.ee_frame_id].placement.translation))
    return max(total, 0.2)


class Scene:
    """A robot, its contact surface, force arrows and trail in a meshcat viewer.

    One scene per viewer: building a scene first deletes the viewer's ``/meshcat/motionforce``
    node (so re-running a notebook cell does not stack drawings).

    Args:
        robot: the :class:`~motionforce.Robot` (built from a URDF, so that its meshes can
            be loaded).
        constraint: the contact constraint to draw (None: no surface).
        geometry: ``"visual"`` (the URDF's meshes) or ``"collision"`` (lighter: ~1 MB
            instead of ~15 MB for the Panda in a static HTML export).
        viewer: where to draw: None starts a :class:`MeshcatServer` owned (and closed) by
            this scene; a :class:`MeshcatServer` (not closed by the scene); or a
            ``meshcat.Visualizer`` (used as is).
        q: configuration shown first (default ``robot.q_ref``).
        t: time (s) of the first view (placement of moving surfaces).
        points: (N, 3) end-effector positions (m) near which surfaces are drawn (e.g.
            ``log.position``); default the end-effector position at ``q``. Also drawn as
            the trail when ``trail=True``.
        times: (N,) times (s) of ``points``, for moving surfaces.
        trail: draw ``points`` as the trail (only if ``points`` is given).
        newtons_per_metre: arrow scale, N per metre of arrow.
        arrow_radius: shaft radius of the measured force arrow (m); default 0.8 % of the
            arm's reach (the sum of its joint offsets), between 5 mm and 3 cm.
        surface_extent: side of plane patches / sampled grids, length of cylinders (m);
            default from ``points``.
        camera: ``"auto"`` (planar arms: a top view centred between the base and the
            points; others: an oblique view of the arm and its end-effector), None (meshcat's
            default) or a camera position (3,) in metres looking at the origin (see
            :meth:`set_camera` for a target).

    Raises:
        RobotModelError: ``geometry`` is not ``"visual"``/``"collision"``, or the robot has
            no URDF to read meshes from.
        VisualizationError: a bad ``viewer``, ``camera`` or ``newtons_per_metre``.
    """

    def __init__(
        self,
        robot: Robot,
        constraint: Constraint | None = None,
        *,
        geometry: str = "visual",
        viewer: Any | None = None,
        q: Sequence[float] | FloatArray | None = None,
        t: float = 0.0,
        points: Any | None = None,
        times: Any | None = None,
        trail: bool = True,
        newtons_per_metre: float = DEFAULT_NEWTONS_PER_METRE,
        arrow_radius: float | None = None,
        surface_extent: float | None = None,
        camera: str | Sequence[float] | None = "auto",
    ) -> None:
        if geometry not in _GEOMETRY_KINDS:
            raise RobotModelError(
                f"geometry must be 'visual' or 'collision', got {geometry!r}; 'collision' is "
                "lighter for static HTML exports."
            )
        newtons_per_metre = as_positive(
            newtons_per_metre,
            "newtons_per_metre",
            what="N per metre of arrow",
            example="20.0",
            error=VisualizationError,
        )
        self._robot = robot
        self._constraint = constraint
        self._geometry_kind = geometry
        self._newtons_per_metre = float(newtons_per_metre)
        self._owned_server: MeshcatServer | None = None
        geom = robot.geometry_model(geometry)  # raises RobotModelError without a URDF
        if viewer is None:
            self._owned_server = MeshcatServer()
            self._server: MeshcatServer | None = self._owned_server
            self._vis = self._owned_server.visualizer()
        elif isinstance(viewer, MeshcatServer):
            self._server = viewer
            self._vis = viewer.visualizer()
        elif isinstance(viewer, meshcat.Visualizer):
            self._server = None
            self._vis = viewer
        else:
            raise VisualizationError(
                f"viewer must be None, a MeshcatServer or a meshcat.Visualizer, got "
                f"{type(viewer).__name__} ({viewer!r:.80}). Pass None to start a local "
                "server, or a MeshcatServer() you keep open."
            )
        try:
            self._build(geom, q, float(t), points, times, trail, arrow_radius, surface_extent)
            if camera == "auto":
                self._auto_camera()
            elif camera is not None and not isinstance(camera, str):
                self.set_camera(camera)
            elif camera is not None:
                raise VisualizationError(
                    f"camera must be 'auto', None or a position (3,) in metres, got {camera!r}. "
                    "Pass e.g. camera=(1.5, 1.5, 1.0), or 'auto' to frame the robot."
                )
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ construction
    def _build(
        self,
        geom: pin.GeometryModel,
        q: Any,
        t: float,
        points: Any,
        times: Any,
        trail: bool,
        arrow_radius: float | None,
        extent: float | None,
    ) -> None:
        robot = self._robot
        if arrow_radius is None:
            arrow_radius = float(np.clip(0.008 * _reach(robot), 0.005, 0.03))
        self._root = self._vis[ROOT]
        self._root.delete()
        self._pin = MeshcatVisualizer(robot.model, None, geom)
        self._pin.initViewer(viewer=self._vis)
        self._pin.loadViewerModel(rootNodeName=f"{ROOT}/robot")
        self._geom = geom
        self._geom_data = geom.createData()
        self._data = robot.model.createData()
        self._geometry_nodes = [f"{ROOT}/robot/visuals/{obj.name}" for obj in geom.geometryObjects]
        q0 = robot.q_ref if q is None else as_vector(q, robot.nq, "q")
        self._q0 = np.array(q0, dtype=float)
        self._pin.display(self._q0)
        tip, rotation = self._ee(self._q0)
        P = None if points is None else np.asarray(points, dtype=float)
        anchors = P if P is not None else tip.reshape(1, 3)
        self._anchors = np.asarray(anchors, dtype=float).reshape(-1, 3)
        self._parts: list[SurfacePart] = []
        if self._constraint is not None:
            self._parts = surface_parts(
                self._constraint,
                points=anchors,
                times=times if P is not None else None,
                t=t,
                extent=extent,
                rotation=rotation,
            )
        for part in self._parts:
            node = self._root["surface"][part.name]
            node.set_object(part.geometry, part.material)
            node.set_transform(part.placement(t))
        self._styles = {
            "measured": ArrowStyle.measured(float(arrow_radius)),
            "desired": ArrowStyle.desired(float(arrow_radius)),
        }
        for name, style in self._styles.items():
            node = self._root["arrows"][name]
            node["shaft"].set_object(style.shaft_geometry(), style.material())
            node["head"].set_object(style.head_geometry(), style.material())
            self._send_arrow(name, arrow_pose(tip, np.zeros(3), style))
        self._trail: list[FloatArray] = []
        if P is not None and trail:
            self.set_trail(P)

    def _ee(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        model, data = self._robot.model, self._data
        pin.forwardKinematics(model, data, q)
        M = pin.updateFramePlacement(model, data, self._robot.ee_frame_id)
        return np.array(M.translation), np.array(M.rotation)

    def _auto_camera(self) -> None:
        reach = _reach(self._robot)
        planar = set(self._robot.workspace) <= _PLANAR_AXES
        if planar:
            target = 0.5 * self._anchors.mean(axis=0)
            target[2] = 0.0
            self.set_camera(target + np.array([0.0, -0.1 * reach, 1.25 * reach]), target)
        else:
            tip, _ = self._ee(self._q0)
            target = np.array([0.5 * tip[0], 0.5 * tip[1], 0.6 * tip[2]])
            direction = np.array([1.0, 0.9, 0.6]) / np.linalg.norm([1.0, 0.9, 0.6])
            self.set_camera(target + 1.0 * reach * direction, target)

    # ------------------------------------------------------------------ properties
    @property
    def robot(self) -> Robot:
        return self._robot

    @property
    def constraint(self) -> Constraint | None:
        return self._constraint

    @property
    def viewer(self) -> Any:
        """The ``meshcat.Visualizer`` drawn into."""
        return self._vis

    @property
    def server(self) -> MeshcatServer | None:
        """The :class:`MeshcatServer` (None when a bare ``meshcat.Visualizer`` was given)."""
        return self._server

    @property
    def pinocchio_visualizer(self) -> MeshcatVisualizer:
        """Pinocchio's ``MeshcatVisualizer`` that draws the robot."""
        return self._pin

    @property
    def newtons_per_metre(self) -> float:
        """Arrow scale: N per metre of arrow."""
        return self._newtons_per_metre

    @property
    def surface(self) -> tuple[SurfacePart, ...]:
        """The drawn surface parts."""
        return tuple(self._parts)

    @property
    def geometry_nodes(self) -> tuple[str, ...]:
        """Paths (relative to ``/meshcat``) of the robot's geometry nodes."""
        return tuple(self._geometry_nodes)

    @property
    def node_paths(self) -> dict[str, list[str]]:
        """Full meshcat paths of what the scene drew, by role.

        Keys: ``"robot"``, ``"surface"``, ``"arrows"`` (measured, desired) and ``"trail"``.
        """
        base = f"/meshcat/{ROOT}"
        return {
            "robot": [f"/meshcat/{p}" for p in self._geometry_nodes],
            "surface": [f"{base}/surface/{p.name}" for p in self._parts],
            "arrows": [f"{base}/arrows/measured", f"{base}/arrows/desired"],
            "trail": [f"{base}/trail"],
        }

    @property
    def url(self) -> str:
        """URL of the live viewer page."""
        return str(self._vis.url())

    # ------------------------------------------------------------------ drawing
    def geometry_placements(self, q: npt.ArrayLike) -> list[tuple[str, FloatArray]]:
        """``(node path relative to /meshcat, 4 x 4 world placement)`` of each geometry.

        Placements are unscaled (mesh scales are set once by the static display).
        """
        model = self._robot.model
        qv = as_vector(q, model.nq, "q")
        pin.forwardKinematics(model, self._data, qv)
        pin.updateGeometryPlacements(model, self._data, self._geom, self._geom_data)
        return [
            (node, np.array(self._geom_data.oMg[i].homogeneous))
            for i, node in enumerate(self._geometry_nodes)
        ]

    def end_effector_position(self, q: npt.ArrayLike) -> FloatArray:
        """End-effector origin (m, world) at ``q``."""
        return self._ee(as_vector(q, self._robot.nq, "q"))[0]

    def arrow_poses(
        self, tip: Any, wrench: Any | None, wrench_desired: Any | None
    ) -> dict[str, ArrowPose]:
        """Poses of the two arrows for workspace wrenches at the contact point ``tip`` (m).

        ``None`` draws a zero (collapsed) arrow.
        """
        ws = self._robot.workspace
        out = {}
        for name, w in (("measured", wrench), ("desired", wrench_desired)):
            f = np.zeros(3) if w is None else force_vector(w, ws)
            out[name] = arrow_pose(tip, f, self._styles[name], self._newtons_per_metre)
        return out

    def _send_arrow(self, name: str, pose: ArrowPose) -> None:
        node = self._root["arrows"][name]
        node.set_transform(pose.group)
        node["shaft"].set_transform(pose.shaft_matrix())
        node["head"].set_transform(pose.head_matrix())

    def display(
        self,
        q: Any,
        t: float | None = None,
        wrench: Any | None = None,
        wrench_desired: Any | None = None,
    ) -> None:
        """Show the robot at ``q``, moving surfaces at ``t`` (s) and the force arrows.

        Args:
            q: configuration (nq,).
            t: time (s) for moving surfaces; None leaves them where they are.
            wrench: measured wrench ON the surface, workspace components (k,) (N, N m).
            wrench_desired: desired wrench, same convention.
        """
        qv = as_vector(q, self._robot.nq, "q")
        self._pin.display(qv)
        if t is not None:
            for part in self._parts:
                if part.is_moving:
                    self._root["surface"][part.name].set_transform(part.placement(float(t)))
        tip, _ = self._ee(qv)
        for name, pose in self.arrow_poses(tip, wrench, wrench_desired).items():
            self._send_arrow(name, pose)

    def set_trail(self, points: npt.ArrayLike) -> None:
        """Draw the end-effector path ``points`` (N, 3) (m) as a yellow line."""
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ShapeError(
                f"trail points must be an (N, 3) array, got shape {P.shape}. Pass positions "
                "in metres, one row per point (e.g. log.position)."
            )
        self._root["trail"].delete()
        if len(P) < 2:
            return
        line = mg.Line(
            mg.PointsGeometry(P.T.astype(np.float32)),
            mg.LineBasicMaterial(color=TRAIL_COLOR, linewidth=2.0),
        )
        self._root["trail"]["line"].set_object(line)

    def clear_trail(self) -> None:
        """Remove the trail (and a replay's trail segments)."""
        self._root["trail"].delete()

    def set_camera(
        self,
        position: Sequence[float] | FloatArray,
        target: Sequence[float] | FloatArray = (0.0, 0.0, 0.0),
    ) -> None:
        """Place the camera at ``position`` (m, world) looking at ``target`` (m, world).

        meshcat 0.3.2's orbit controls always look at the viewer's origin, and its commands
        cannot move that point; so a non-zero ``target`` is made the viewer's origin by
        translating the scene's root node (and meshcat's ``/Grid`` and ``/Axes``) by
        ``-target``. The camera is ``/Cameras/default/rotated/<object>``, property
        ``position`` in meshcat's y-up axes ``[x, z, -y]`` (Pinocchio 4.1's
        ``setCameraPosition`` fails with meshcat 0.3.2).
        """
        p = as_vector(position, 3, "camera position")
        c = as_vector(target, 3, "camera target")
        T = np.eye(4)
        T[:3, 3] = -c
        for node in (self._root, self._vis["/Grid"], self._vis["/Axes"]):
            node.set_transform(T)
        d = p - c
        self._vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(d[0]), float(d[2]), float(-d[1])]
        )

    def set_background(
        self, top: Sequence[float] = (0.0, 0.0, 0.0), bottom: Sequence[float] | None = None
    ) -> None:
        """Background gradient colours, RGB in [0, 1] (default plain black)."""
        bottom = top if bottom is None else bottom
        self._vis["/Background"].set_property("top_color", [float(x) for x in top])
        self._vis["/Background"].set_property("bottom_color", [float(x) for x in bottom])

    def show_grid(self, visible: bool = True) -> None:
        """Show or hide meshcat's ground grid."""
        self._vis["/Grid"].set_property("visible", bool(visible))

    def show_axes(self, visible: bool = True) -> None:
        """Show or hide meshcat's world axes."""
        self._vis["/Axes"].set_property("visible", bool(visible))

    # ------------------------------------------------------------------ output
    def static_html(self) -> str:
        """The whole scene (and its animation, if any) as one standalone HTML page."""
        return str(self._vis.static_html())

    def jupyter_cell(self, height: int = 400) -> Any:
        """An IPython HTML iframe of the LIVE viewer (needs the server running)."""
        return self._vis.jupyter_cell(height=height)

    def render_static(self, height: int = 400) -> Any:
        """An IPython HTML snapshot that needs no server (the scene is embedded)."""
        return self._vis.render_static(height=height)

    def close(self) -> None:
        """Close the server this scene started (a server or viewer given to it stays)."""
        if self._owned_server is not None:
            self._owned_server.close()
            self._owned_server = None

    def __enter__(self) -> Scene:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        kinds = ", ".join(p.name for p in self._parts) or "no surface"
        return f"Scene({self._robot.name!r}, {kinds}, geometry={self._geometry_kind!r})"
