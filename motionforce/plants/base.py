"""The plant interface: what a control loop needs from a simulated (or real) arm.

A control loop at period ``T`` does, at every sample::

    q, v = plant.state()               # measured configuration and velocity
    w = plant.contact_wrench()         # the true contact wrench omega_c now (a sensor
                                       # model adds bias, noise, delay: motionforce.sensor)
    tau = controller.compute(plant.time, q, v, w)
    plant.advance(tau, T)              # hold tau (zero-order hold) for T seconds

:class:`Plant` is that interface, as a :class:`typing.Protocol`: the package's own
Pinocchio plant (:class:`motionforce.plants.pinocchio.PinocchioPlant`, rigid or compliant
contact, friction) and the MuJoCo plant (:class:`motionforce.plants.mujoco.MujocoPlant`)
implement it, and a driver for a real robot can too. Frames, units and the wrench sign
follow :mod:`motionforce.conventions`: ``omega_c`` is the wrench the end-effector exerts
ON the surface, at the end-effector frame origin, world axes, workspace components.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy.typing as npt

from .._validation import FloatArray
from ..robot import Robot

__all__ = ["Plant"]


@runtime_checkable
class Plant(Protocol):
    """A plant a sampled control loop can drive (see the module docstring)."""

    @property
    def robot(self) -> Robot:
        """The plant's arm (its joints match the controller's; its inertias may differ)."""
        ...

    @property
    def time(self) -> float:
        """The plant's current time, s."""
        ...

    def reset(self, q: npt.ArrayLike, v: npt.ArrayLike, t: float = 0.0) -> None:
        """Put the arm at ``(q, v)`` (nq,), (nv,) at time ``t`` (s), at rest on nothing:
        no torque is applied until the next :meth:`advance`."""
        ...

    def state(self) -> tuple[FloatArray, FloatArray]:
        """``(q, v)`` now (copies), Pinocchio coordinates."""
        ...

    def contact_wrench(self) -> FloatArray:
        """The true contact wrench ``omega_c`` (k,) now, with the torque being applied: the
        wrench the end-effector exerts ON the surface, ``LOCAL_WORLD_ALIGNED``, N and N m;
        zeros when there is no contact."""
        ...

    def in_contact(self) -> bool:
        """True when the tool touches the surface now."""
        ...

    def advance(self, tau: npt.ArrayLike, duration: float) -> None:
        """Apply the joint torque ``tau`` (nv,), N m, held constant for ``duration`` s (the
        plant clips it to its effort limits if it was built to)."""
        ...

    def remove_surface(self) -> None:
        """Take the surface away from now on (a contact-loss test: the table disappears)."""
        ...
