"""Live display during a run, rate-limited so that it never slows the loop noticeably.

:class:`LiveView` wraps a :class:`~motionforce.viz.Scene`. Call :meth:`LiveView.update` at
every step of your loop (control loop, simulation, log playback); it sends to meshcat only
when ``1 / rate_hz`` seconds of wall time have passed since the last send, and otherwise
returns after one clock read and one comparison (well under a microsecond). A send costs
one ZeroMQ round trip per robot geometry plus six for the arrows (about 0.1 ms each), so at
30 Hz the display takes a few per cent of one core at most.

Example, in your own loop (a real arm, or your own plant)::

    live = LiveView(scene, rate_hz=30)
    while running:
        t, q, v, wrench = read_robot()               # wrench ON the surface (k,)
        send_torque(controller.compute(t, q, v, wrench))
        live.update(t, q, wrench)                    # or also a desired wrench (k,)
    live.flush()                                     # send the very last state

or to play a recorded :class:`~motionforce.SimulationLog` at the rate of the wall clock.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from .._validation import FloatArray, as_int, as_positive, as_vector
from .scene import Scene
from .server import VisualizationError

__all__ = ["LiveView"]


class LiveView:
    """Rate-limited live display of a robot's state on a :class:`Scene`.

    Args:
        scene: where to draw.
        rate_hz: largest number of sends per second of wall time (> 0).
        trail: append the end-effector position at each send and redraw the trail.
        max_trail_points: keep the trail to its last points (each send redraws it), >= 2.
        clock: the wall clock, s (default :func:`time.perf_counter`); any monotonic
            function of no arguments, e.g. a fake clock in a test.

    Raises:
        VisualizationError: ``rate_hz`` not a positive number, ``max_trail_points`` not an
            integer >= 2, ``clock`` not callable.
    """

    def __init__(
        self,
        scene: Scene,
        rate_hz: float = 30.0,
        *,
        trail: bool = True,
        max_trail_points: int = 2000,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        rate = as_positive(
            rate_hz,
            "rate_hz",
            what="the largest number of sends per second",
            example="30.0",
            error=VisualizationError,
        )
        keep = as_int(
            max_trail_points,
            "max_trail_points",
            minimum=2,
            what="the trail points kept",
            example=2000,
            error=VisualizationError,
        )
        if not callable(clock):
            raise VisualizationError(
                f"clock must be a function of no arguments returning seconds, got {clock!r} "
                f"(type {type(clock).__name__}). Pass e.g. clock=time.perf_counter, or omit it."
            )
        self._clock = clock
        self._scene = scene
        self._period = 1.0 / rate
        self._next = -math.inf
        self._trail_on = bool(trail)
        self._max = keep
        self._trail: list[FloatArray] = []
        self._pending: tuple[float, Any, Any, Any] | None = None
        self.sends = 0
        """Number of updates sent to meshcat so far."""

    @property
    def rate_hz(self) -> float:
        return 1.0 / self._period

    @property
    def scene(self) -> Scene:
        return self._scene

    def update(
        self,
        t: float,
        q: npt.ArrayLike,
        wrench: npt.ArrayLike | None = None,
        wrench_desired: npt.ArrayLike | None = None,
    ) -> bool:
        """Show ``(t, q, wrench, wrench_desired)`` if the rate allows; True if sent.

        Args:
            t: time (s), for moving surfaces.
            q: configuration (nq,). It is only read when the update is sent.
            wrench, wrench_desired: measured and desired wrenches ON the surface,
                workspace components (N, N m), or None (no arrow).
        """
        now = self._clock()
        if now < self._next:
            self._pending = (t, q, wrench, wrench_desired)
            return False
        self._next = now + self._period
        self._pending = None
        self._send(t, q, wrench, wrench_desired)
        return True

    def flush(self) -> bool:
        """Send the last state that :meth:`update` skipped, if any; True if sent.

        The arrays given to the skipped :meth:`update` are read now: pass copies if your
        loop overwrites them in place.
        """
        if self._pending is None:
            return False
        t, q, wrench, wrench_desired = self._pending
        self._pending = None
        self._next = self._clock() + self._period
        self._send(t, q, wrench, wrench_desired)
        return True

    def _send(self, t: float, q: Any, wrench: Any, wrench_desired: Any) -> None:
        scene = self._scene
        qv = as_vector(q, scene.robot.nq, "q")
        scene.display(qv, t, wrench, wrench_desired)
        if self._trail_on:
            self._trail.append(scene.end_effector_position(qv))
            if len(self._trail) > self._max:
                del self._trail[: len(self._trail) - self._max]
            if len(self._trail) >= 2:
                scene.set_trail(np.array(self._trail))
        self.sends += 1

    def reset_trail(self) -> None:
        """Forget the trail points (and remove the drawn trail)."""
        self._trail = []
        self._scene.clear_trail()
