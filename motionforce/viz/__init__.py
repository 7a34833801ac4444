"""Views of motionforce runs in meshcat: scenes, replays, standalone HTML, live display.

* :class:`MeshcatServer`: a meshcat server bound to ``127.0.0.1`` (``host=`` to expose it),
  stopped by ``close()``, a ``with`` block or at exit (:mod:`motionforce.viz.server`).
* :class:`Scene`: the robot (Pinocchio's ``MeshcatVisualizer``), the constraint's surface
  (:mod:`motionforce.viz.surfaces`), the force arrows (legend in
  :mod:`motionforce.viz.arrows`: measured solid red, desired translucent green) and the
  end-effector trail (yellow) (:mod:`motionforce.viz.scene`).
* :func:`replay` / :func:`write_replay_html`: a log as a meshcat animation / one standalone
  HTML file (:mod:`motionforce.viz.replay`).
* :class:`LiveView`: rate-limited display during a run (:mod:`motionforce.viz.live`).
"""

from .arrows import (
    DEFAULT_NEWTONS_PER_METRE,
    DESIRED_COLOR,
    MEASURED_COLOR,
    ArrowPose,
    ArrowStyle,
    arrow_pose,
    force_vector,
)
from .live import LiveView
from .replay import frame_rows, replay, write_replay_html
from .scene import ROOT, TRAIL_COLOR, Scene
from .server import MeshcatServer, MeshcatServerError, VisualizationError, close_all_servers
from .surfaces import SURFACE_COLOR, SurfacePart, sample_zero_set, surface_parts

__all__ = [
    "DEFAULT_NEWTONS_PER_METRE",
    "DESIRED_COLOR",
    "MEASURED_COLOR",
    "ROOT",
    "SURFACE_COLOR",
    "TRAIL_COLOR",
    "ArrowPose",
    "ArrowStyle",
    "LiveView",
    "MeshcatServer",
    "MeshcatServerError",
    "Scene",
    "SurfacePart",
    "VisualizationError",
    "arrow_pose",
    "close_all_servers",
    "force_vector",
    "frame_rows",
    "replay",
    "sample_zero_set",
    "surface_parts",
    "write_replay_html",
]
