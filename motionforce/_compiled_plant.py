"""The Simulator's glue to the compiled plant and RK4 step (internal; issue 11).

:func:`make_plant_kernel` builds the C++ twin (``motionforce/_ext/plant.hpp``, ``Plant``)
of a :class:`~motionforce.plants.contact_dynamics.ContactDynamics`, the reference
implementation, for the plant's own model and surface, or returns None where the C++ does
not apply (no compiled module, a surface written in Python). :class:`CompiledStage` runs
one step of the continuous :class:`~motionforce.Simulator` in one C++ call: the four RK4
stages (the controller's compiled kernel in mode 1, then the plant with the force loop
closed through the controller's affine torque) and the update, the motion reference
sampled here at ``t``, ``t + dt/2`` and ``t + dt``. A step it declines (code != 0) leaves
the state as it was: the Simulator then runs its Python path for that step, which raises
or warns with the package's messages.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._compiled import compiled_step_module
from ._compiled_constraints import encode
from ._validation import FloatArray
from .references import JointFunction

__all__ = ["CompiledStage", "make_plant_kernel", "sync_partition"]


def make_plant_kernel(dynamics: Any, effort: FloatArray, clip: bool) -> Any | None:
    """The compiled plant (``_cstep.Plant``) of ``dynamics`` (a ``ContactDynamics``) with the
    effort limits ``effort`` (nv,) applied when ``clip``, or None."""
    module = compiled_step_module()
    if module is None:
        return None
    c = dynamics.constraint
    program = np.zeros(0) if c is None else encode(c)
    if program is None:
        return None
    opts = dynamics.kernel_options()
    opts["effort"] = np.asarray(effort, dtype=float)
    opts["clip"] = bool(clip)
    return module.Plant(dynamics.robot.model, opts, program)


class CompiledStage:
    """One RK4 step of the continuous Simulator in C++ (see the module docstring).

    Args:
        kernel: the controller's :class:`~motionforce._compiled_step.CompiledKernel`.
        plant: the ``_cstep.Plant`` of :func:`make_plant_kernel`.
        motion: the controller's motion reference (sampled at each step).
        check: run ContactDynamics.check's test at the first stage (a failure: code 2).
        nq, nv: the robot's sizes.
    """

    def __init__(
        self, kernel: Any, plant: Any, motion: Any, *, check: bool, nq: int, nv: int
    ) -> None:
        module = compiled_step_module()
        if module is None:  # pragma: no cover - the caller built the plant with it
            raise RuntimeError("internal: no compiled module")
        self._stage = module.Stage(kernel.kernel, plant, check)
        self._buf = np.zeros(self._stage.size())
        self._stage.attach(self._buf)
        self._motion = motion
        self._fn = motion.function if type(motion) is JointFunction else None
        self._nq, self._nv = nq, nv
        #: views on the buffer, by section name: the state ``q``, ``v``, ``Z``, ``W`` (a
        #: step updates them in place), ``refs`` and the first stage's record
        self.views: dict[str, FloatArray] = {
            str(n): self._buf[int(o) : int(o) + int(z)] for n, o, z in self._stage.layout()
        }
        self._refs = self.views["refs"].reshape(3, nq + 2 * nv)
        self._t_end: float | None = None  # the time of the sample in row 2

    def _put(self, row: int, t: float) -> bool:
        """The motion sample at ``t`` into row ``row``; False for a sample of the wrong
        shape or type, or not finite (the Python path reports it).

        A :class:`~motionforce.references.JointFunction`'s function is called directly: its
        arrays, if contiguous float64 vectors of the right sizes, are checked finite and
        copied in C++ (the checks of :meth:`~motionforce.references.JointFunction.sample`);
        anything else goes through its :meth:`~motionforce.references.JointFunction.checked`
        (the function is called once either way)."""
        nq, nv = self._nq, self._nv
        r = self._refs[row]
        fn = self._fn
        if fn is None:
            ref = self._motion.sample(t)
        else:
            out = fn(t)
            if self._stage.put_sample(row, out):
                return True
            ref = self._motion.checked(out, t)  # raises for a bad sample
        q, v, a = ref.q, ref.v, ref.a
        if not (
            type(q) is np.ndarray
            and type(v) is np.ndarray
            and type(a) is np.ndarray
            and q.shape == (nq,)
            and v.shape == (nv,)
            and a.shape == (nv,)
        ):
            return False
        r[:nq] = q
        r[nq : nq + nv] = v
        r[nq + nv :] = a
        return True

    def bind_log(self, buf: Any, effort: FloatArray) -> None:
        """Write the record of each step given a ``log_row`` into that row of ``buf`` (a
        :class:`~motionforce.log.LogBuffer`; ``effort`` (nv,): the limits of its
        ``saturated`` column, ``|tau| >= effort``)."""
        self._stage.bind_log(buf.arrays(), np.asarray(effort, dtype=float))

    def step(self, t: float, dt: float, full: bool, log_row: int = -1) -> int:
        """One step from the state in :attr:`views` at ``t``, updated in place (0); ``full``
        False: the first stage only (the record). A code != 0: declined, nothing changed.
        ``log_row`` >= 0: the record (the state at ``t`` and its first stage) is also
        written into that row of the bound log (:meth:`bind_log`)."""
        refs = self._refs
        if self._t_end == t:
            refs[0] = refs[2]  # the last step's end sample is this step's start
        elif not self._put(0, t):
            return -100
        self._t_end = None
        if full:
            if not (self._put(1, t + 0.5 * dt) and self._put(2, t + dt)):
                return -100
            self._t_end = t + dt
        code: int = self._stage.rk4(t, dt, full, log_row)
        if code != 0:
            self._t_end = None
        return code


def sync_partition(ctrl: Any) -> None:
    """The partition the controller's compiled kernel used last becomes its manifold's."""
    kernel, man = ctrl.compiled_kernel, ctrl.manifold
    if kernel is not None and man is not None:
        part = kernel.used_partition()
        if part is not man.partition:
            man.set_partition(part)
