"""The controller's glue to the compiled kernel (internal; see :mod:`motionforce._compiled`).

:class:`CompiledKernel` holds the C++ :class:`Kernel` of one controller (``_ext/kernel.hpp``)
and the one float64 buffer it works in: the callbacks' inputs and outputs, the controller's
state while the kernel runs (integrals, the previous call, the friction filter, the
partition) and every output of a step. It runs the step on plain inputs, builds the
:class:`~motionforce.control_output.ControlOutput` of a step from the buffer (a copy, so a
record stays valid after the next step), and hands the state to and from the Python law,
which runs every step the kernel declines (and raises the package's errors).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ._controller_checks import compiled_step_refusal
from ._validation import FloatArray, as_vector
from .control_output import ControlOutput
from .errors import InvalidReferenceError
from .partition import ManifoldState, Partition

__all__ = ["CompiledKernel", "CompiledSteps", "fd_spec", "make_compiled_step"]

_ZERO_FORCE, _CONSTRAINT_FORCE, _FORCE_CALLBACK, _FORCE_FUNCTION = 0, 1, 2, 3
#: the sections of the kernel's buffer that are matrices (row-major; the others are vectors)
_MATRICES = frozenset(("R", "G", "G_w", "gain", "A", "grad_g", "J_g", "J_E", "Pi_f", "L"))
#: the sections a record copies, in the order CompiledKernel.record unpacks them
_RECORD = (
    "h", "G", "G_w", "h_t", "A", "gamma", "grad_g", "J_g", "gbar", "accel", "J_E", "Pi_f",
    "tau_free", "gain", "e", "e_dot", "z", "rate_out", "u", "qdd", "w_des", "w_raw",
    "tau_motion",
)  # fmt: skip


class CompiledKernel:
    """The compiled law of one controller, its buffer and the views on it.

    Args:
        kernel: the ``_cstep.Kernel``.
        constraint: the controller's constraint (called back when ``python_constraint``).
        force: the controller's force reference (called back unless it is a
            ``ConstraintForce`` or ``ZeroForce``).
        python_constraint: the kernel has no compiled program for the constraint.
        fd_spec: the user functions the kernel differentiates itself (:func:`fd_spec`), or
            None.
        trusted_force: the force reference is one of the package's (no output check).
        limits: the controller's effort limits (nv,) or None.
    """

    def __init__(
        self,
        kernel: Any,
        constraint: Any,
        force: Any,
        *,
        nq: int,
        nv: int,
        python_constraint: bool,
        force_kind: int,
        trusted_force: bool,
        limits: FloatArray | None,
        fd_spec: dict[str, Any] | None = None,
    ) -> None:
        self._kernel = kernel
        self._buf = np.zeros(kernel.size())
        kernel.attach(self._buf)
        self._layout = [(str(n), int(o), int(r), int(c)) for n, o, r, c in kernel.layout()]
        self.views: dict[str, FloatArray] = {}
        for name, off, r, c in self._layout:
            self.views[name] = self._view(self._buf, name, off, r, c)
        v = self.views
        self._nq, self._nv = nq, nv
        self._k = v["w_raw"].size
        self._m = v["h"].size
        self._limits = limits
        v["dep"][:] = -1.0
        self._constraint, self._force = constraint, force
        self._trusted_force = trusted_force
        callback = self._terms_callback if python_constraint else None
        kernel.set_callbacks(
            fd_spec if fd_spec is not None else callback,  # fd.hpp differentiates fd_spec
            self._force_callback if force_kind == _FORCE_CALLBACK else None,
        )
        if force_kind == _FORCE_FUNCTION:  # a WrenchFunction: its function, called directly
            kernel.set_force_function(force.function, self._force_check)
        self.check_projection = force_kind in (_FORCE_CALLBACK, _FORCE_FUNCTION)
        self.compiled_terms = not python_constraint and fd_spec is None
        #: how the kernel gets the constraint's terms: "compiled", "finite differences" (of
        #: the user's functions, in C++: fd.hpp) or "callback" (the Python constraint)
        self.terms = (
            "finite differences" if fd_spec is not None
            else "callback" if python_constraint else "compiled"
        )  # fmt: skip
        #: the kernel's step, ``(t, q, v, w, q_D, qd_D, qdd_D, mode) -> code`` (mode 0:
        #: compute, 1: evaluate; code < 0: it declined, 1: it chose another partition)
        self.run = kernel.step
        #: the step's torque (nv,): a view on the buffer, valid until the next step
        self.tau = self.views["tau"]
        #: 1.0 when the last step's desired wrench had a motion-subspace part (:meth:`leak`)
        self.leaked = self.views["leak"]
        self.owns_state = False  # True while the state section is the controller's state
        self.partition: Partition | None = None  # the partition the kernel last used
        self._dep_raw: list[float] = []  # its dependent joints as the buffer holds them
        # the record's sections: (slice, shape or None) in the order record() reads them
        where = {name: (off, r, c) for name, off, r, c in self._layout}
        self._record_slices = [
            (slice(where[n][0], where[n][0] + where[n][1] * where[n][2]),
             (where[n][1], where[n][2]) if n in _MATRICES else None)
            for n in _RECORD
        ]  # fmt: skip

    @property
    def kernel(self) -> Any:
        """The ``_cstep.Kernel`` (for C++ users such as a compiled simulator stage, which
        run its step in mode 1 with ``Z_in`` / ``W_in`` set, and read its outputs)."""
        return self._kernel

    @staticmethod
    def _view(buf: FloatArray, name: str, off: int, r: int, c: int) -> FloatArray:
        x = buf[off : off + r * c]
        return x.reshape(r, c) if name in _MATRICES else x

    # ------------------------------------------------------------------ callbacks
    def _terms_callback(self, t: float, placement: pin.SE3, nu: FloatArray) -> None:
        """The Python constraint's terms into the buffer (a wrong shape raises, and the
        kernel declines: the Python law then diagnoses it)."""
        v = self.views
        m = self._m
        terms = self._constraint.evaluate(placement, t, nu)
        h, G, h_t, c = terms.h, terms.G, terms.h_t, terms.drift
        if np.shape(h) != (m,) or np.shape(G) != (m, 6) or np.shape(h_t) != (m,):
            raise ValueError("constraint terms of the wrong shape")
        if np.shape(c) != (m,):
            raise ValueError("constraint drift of the wrong shape")
        v["h"][:] = h
        v["G"][:] = G
        v["h_t"][:] = h_t
        v["drift"][:] = c

    def _force_callback(self, t: float, placement: pin.SE3) -> None:
        """The force reference's wrench into the buffer."""
        v = self.views
        w = self._force.wrench(placement, t, v["G_w"].copy())
        if not self._trusted_force:
            w = as_vector(w, self._k, "wrench", error=InvalidReferenceError)
        v["w_raw"][:] = w

    def _force_check(self, value: Any, t: float) -> None:
        """A WrenchFunction's value that is not a float64 array (k,), checked, into the buffer."""
        self.views["w_raw"][:] = self._force.checked(value, t, self._k)

    # ------------------------------------------------------------------ state
    def push_state(
        self,
        integral: FloatArray,
        force_integral: FloatArray,
        last: tuple[float, FloatArray, FloatArray, bool] | None,
        friction: Any,
    ) -> None:
        """Make the controller's state (Python) the kernel's (``friction``: the measured
        compensation's ``(t, y)`` or None)."""
        v = self.views
        v["Z"][:] = integral
        v["W"][:] = force_integral
        if last is None:
            v["has_last"][0] = 0.0
        else:
            t_prev, rate, ferr, saturated = last
            v["t_prev"][0], v["has_last"][0], v["sat_prev"][0] = t_prev, 1.0, float(saturated)
            v["rate"][:] = rate
            v["ferr"][:] = ferr
        tf, y = friction if friction is not None else (0.0, None)
        v["tf"][0] = tf
        v["has_y"][0] = 0.0 if y is None else 1.0
        if y is not None:
            v["y"][:] = y
        self.owns_state = True

    def pull_state(
        self,
    ) -> tuple[FloatArray, FloatArray, tuple[float, FloatArray, FloatArray, bool] | None, Any]:
        """The kernel's state for the Python law: ``(Z, W, last, (t, y))`` (copies)."""
        v = self.views
        last = None
        if v["has_last"][0]:
            last = (
                float(v["t_prev"][0]), v["rate"].copy(), v["ferr"].copy(), bool(v["sat_prev"][0])
            )  # fmt: skip
        y = v["y"].copy() if v["has_y"][0] else None
        self.owns_state = False
        return v["Z"].copy(), v["W"].copy(), last, (float(v["tf"][0]), y)

    def sync_partition(self, part: Partition | None) -> None:
        """Give the kernel the manifold's partition (None: it chooses one), if it changed."""
        if part is not self.partition:
            self.views["dep"][:] = -1.0 if part is None else part.dependent
            self.partition = part
            self._dep_raw = self.views["dep"].tolist()

    def changed_partition(self, code: int, part: Partition | None) -> Partition | None:
        """The partition the manifold must take after a step that returned ``code`` (1:
        the kernel chose another), or None when ``part`` (the manifold's) is still it."""
        if code == 1 or part is not self.partition:
            return self.used_partition()
        return None

    def used_partition(self) -> Partition:
        """The partition of the last successful step (built when it changed)."""
        raw = self.views["dep"].tolist()
        part = self.partition
        if part is None or raw != self._dep_raw:
            dep = tuple(int(x) for x in raw)
            part = Partition(tuple(i for i in range(self._nv) if i not in dep), dep)
            self.partition = part
            self._dep_raw = raw
        return part

    # ------------------------------------------------------------------ the step
    @staticmethod
    def accepts(t: Any, q: Any, v: Any, wrench: Any, nq: int, nv: int, k: int) -> bool:
        """True for plain inputs: a finite float ``t`` and float64 arrays of the right
        shapes (anything else goes to the Python law, which reports what is wrong)."""
        return (
            type(t) is float
            and math.isfinite(t)
            and type(q) is np.ndarray
            and type(v) is np.ndarray
            and type(wrench) is np.ndarray
            and q.dtype == np.float64
            and v.dtype == np.float64
            and wrench.dtype == np.float64
            and q.shape == (nq,)
            and v.shape == (nv,)
            and wrench.shape == (k,)
        )

    def leak(self) -> bool:
        """The desired wrench of the last step had a motion-subspace part (the kernel's
        copy of :func:`~motionforce._controller_checks.warn_projection`'s test)."""
        return bool(self.leaked[0])

    def record(self, t: float, velocity_scale: float = 1.0) -> ControlOutput:
        """The :class:`ControlOutput` of the last step, from a copy of the buffer."""
        buf = self._buf.copy()
        (h, G, G_w, h_t, A, gamma, grad_g, J_g, gbar, accel, J_E, Pi_f, tau_free, gain, e,
         e_dot, z, rate, u, qdd, w_des, w_raw, tau_motion) = [
            buf[sl] if shape is None else buf[sl].reshape(shape)
            for sl, shape in self._record_slices
        ]  # fmt: skip
        scalars = self.views
        cond, rep = float(scalars["cond"][0]), bool(scalars["repartitioned"][0])
        ms = ManifoldState(
            t, h, G, G_w, h_t, A, gamma, self.used_partition(), grad_g, J_g, gbar, accel, J_E,
            Pi_f, cond, rep,
        )  # fmt: skip
        s, saturated, clipped = scalars["sat"].tolist()
        return ControlOutput(
            t, tau_free, gain, e, e_dot, z, rate, u, qdd, w_des, w_raw, ms,
            None if self._limits is None else tau_motion, self._limits,
            s, bool(saturated), bool(clipped), velocity_scale,
        )  # fmt: skip


class CompiledSteps:
    """The compiled path of :class:`~motionforce.MotionForceController` (a mixin of it:
    its steps by the kernel, and the hand-over of its state to and from the Python law)."""

    _fast: CompiledKernel | None
    _integral: FloatArray
    _force_integral: FloatArray
    _last: Any
    _measured: Any
    _manifold: Any
    _filter: Any
    _nq: int
    _nv: int
    _k: int
    _zero_k: FloatArray
    _kernel_steps: int
    _kernel_record: float | None
    _last_output: Any
    _state_stale: bool
    _warned_projection: bool
    _trusted_motion: bool
    _motion: Any
    _held: Any

    if TYPE_CHECKING:  # the controller's, used here

        def _sample(self, t: float) -> Any: ...

        def _warn_projection(
            self, w_raw: FloatArray, w_des: FloatArray, t: float, stacklevel: int = 4
        ) -> bool: ...

        @property
        def last_output(self) -> ControlOutput: ...

    def _take_state(self) -> None:
        """Make the kernel's state (integrals, previous call, friction filter) the Python
        law's again, before a step the kernel does not take."""
        fast = self._fast
        if fast is not None and fast.owns_state:
            self._integral, self._force_integral, self._last, fs = fast.pull_state()
            if self._measured is not None:
                self._measured.state = fs

    def _prepare_kernel(self) -> Any:
        """The kernel, with the controller's state and partition handed over if needed."""
        fast = self._fast
        if not fast.owns_state:  # type: ignore[union-attr]
            fs = self._measured.state if self._measured is not None else None
            fast.push_state(self._integral, self._force_integral, self._last, fs)  # type: ignore[union-attr]
        fast.sync_partition(self._manifold.partition)  # type: ignore[union-attr]
        return fast

    def _kernel_done(self, fast: Any, code: int, t: float) -> None:
        """After a successful kernel step: keep its partition, warn of a projected wrench."""
        part = fast.changed_partition(code, self._manifold.partition)
        if part is not None:
            self._manifold.set_partition(part)
        self._state_stale = True
        if fast.check_projection and not self._warned_projection and fast.leak():
            v = fast.views
            self._warn_projection(v["w_raw"].copy(), v["w_des"].copy(), t)

    def _compute_compiled(self, t: Any, q: Any, v: Any, wrench: Any) -> FloatArray | None:
        """The compiled kernel's step (all state updates included); None when it declines:
        :meth:`compute` then runs the Python law, which reports errors.

        The common step (the kernel owns the state, the partition is the one it last used,
        no wrench filter, no projected wrench to warn of) makes no Python call besides the
        reference's sample and the kernel's step."""
        if not (type(t) is float and math.isfinite(t)):
            return None  # (the kernel checks q, v and the wrench itself)
        filt = self._filter
        if filt is not None and not CompiledKernel.accepts(
            t, q, v, wrench, self._nq, self._nv, self._k
        ):
            return None
        ref = self._held
        if ref is None:
            ref = self._motion.sample(t) if self._trusted_motion else self._sample(t)
        fast: CompiledKernel = self._fast  # type: ignore[assignment]
        if not fast.owns_state or self._manifold.partition is not fast.partition:
            self._prepare_kernel()
        if filt is not None:
            saved = filt.state
            w = filt.update(wrench)
        else:
            w = wrench
        code: int = fast.run(t, q, v, w, ref.q, ref.v, ref.a, 0)
        if code != 0 or (fast.check_projection and not self._warned_projection and fast.leaked[0]):
            if code < 0:
                if filt is not None:
                    filt.state = saved
                return None
            self._kernel_done(fast, code, t)
        # (code 0: the kernel kept the partition it was given, the manifold's)
        self._state_stale = True
        self._kernel_steps += 1
        self._last_output, self._kernel_record = None, t
        return fast.tau.copy()

    def _evaluate_compiled(
        self, t: float, q: Any, v: Any, Z: FloatArray, W: FloatArray
    ) -> ControlOutput | None:
        """:meth:`evaluate` by the compiled kernel (None when it declines)."""
        if self._kernel_record is not None:  # keep the last compute()'s record first
            self.last_output  # noqa: B018
        ref = self._sample(t)
        fast = self._prepare_kernel()
        fast.views["Z_in"][:] = Z
        fast.views["W_in"][:] = W
        code = fast.run(t, q, v, self._zero_k, ref.q, ref.v, ref.a, 1)
        if code < 0:
            return None
        self._kernel_done(fast, code, t)
        out: ControlOutput = fast.record(t)
        return out


def make_compiled_step(
    compiled: bool | None,
    robot: Any,
    constraint: Any,
    force: Any,
    manifold: Any,
    gains: Any,
    *,
    kf: FloatArray,
    kfi: FloatArray,
    kf_scalar: bool,
    limits: FloatArray | None,
    governed: bool,
    other_friction: bool,
    surface_terms: bool,
    measured: Any,
    trusted_force: bool,
) -> CompiledKernel | None:
    """The compiled kernel of a controller, or None (``compiled``: the controller's option;
    ``True`` raises :class:`InvalidReferenceError` with the reason when it cannot be used;
    ``measured``: the controller's :class:`~motionforce.friction.MeasuredCompensation` or
    None)."""
    from ._compiled import compiled_step_module, warn_unavailable
    from ._compiled_constraints import encode
    from .references import ConstraintForce, WrenchFunction, ZeroForce

    if compiled is False:
        return None
    module = compiled_step_module()
    if module is None and compiled is None and manifold is not None:
        warn_unavailable(stacklevel=4)
    program = spec = None
    if module is not None and constraint is not None:
        program = encode(constraint)
        spec = fd_spec(constraint) if program is None else None
        if spec is not None and spec["kind"] == "motion":  # the kernel runs the inner program
            program = encode(constraint.constraint)
            if program is None:
                spec = None
    why = compiled_step_refusal(
        module is not None, constraint, governed, other_friction, surface_terms,
        frozen_supported=program is not None and spec is None,
    )  # fmt: skip
    if why is not None or module is None or manifold is None:
        if compiled:
            raise InvalidReferenceError(f"compiled=True but {why}.")
        return None
    l = manifold.l  # noqa: E741
    if type(force) is ConstraintForce:
        kind, mags, ramp = _CONSTRAINT_FORCE, force.magnitudes, force.ramp_time
    elif type(force) is ZeroForce:
        kind, mags, ramp = _ZERO_FORCE, np.zeros(1), 0.0
    elif type(force) is WrenchFunction:
        kind, mags, ramp = _FORCE_FUNCTION, np.zeros(1), 0.0
    else:
        kind, mags, ramp = _FORCE_CALLBACK, np.zeros(1), 0.0
    mode, r_local, fc = (0, np.zeros(3), None) if measured is None else measured.kernel_options()
    opts = {
        "frame": int(robot.ee_frame_id),
        "m": int(manifold.m),
        "k": int(robot.workspace_dim),
        "rows": np.asarray(robot.workspace_rows, dtype=float),
        "kp": np.broadcast_to(gains.kp, (l,)).astype(float),
        "kd": np.broadcast_to(gains.kd, (l,)).astype(float),
        "ki": np.broadcast_to(gains.ki, (l,)).astype(float),
        "kf_scalar": bool(kf_scalar),
        "kf": np.asarray(kf, dtype=float),
        "kfi": np.asarray(kfi, dtype=float),
        "kfi_limit": float(gains.kfi_limit),
        "rep_thr": float(manifold.repartition_threshold),
        "sing_thr": float(manifold.singular_threshold),
        "auto_rep": bool(manifold.auto_repartition),
        "force": kind,
        "magnitudes": np.asarray(mags, dtype=float),
        "ramp": float(ramp),
        "fric": int(mode),
        "r_local": np.asarray(r_local, dtype=float),
        "fric_rate": -1.0 if fc is None else 2.0 * math.pi * float(fc),
        "limits": np.zeros(0) if limits is None else np.asarray(limits, dtype=float),
        "frozen": not surface_terms,  # the frozen-surface drift (kernel.hpp, opt.frozen)
    }
    kernel = module.Kernel(
        robot.model,
        opts,
        np.zeros(0) if program is None else program,
        int(manifold.m),
        bool(constraint.is_stationary),
    )
    return CompiledKernel(
        kernel, constraint, force, nq=robot.nq, nv=robot.nv,
        python_constraint=program is None, force_kind=kind, trusted_force=trusted_force,
        limits=limits, fd_spec=spec,
    )  # fmt: skip


def fd_spec(constraint: Any) -> dict[str, Any] | None:
    """What the kernel differentiates itself (``_ext/fd.hpp``), or None: a
    :class:`~motionforce.constraints.FunctionConstraint` (kind ``"function"``: its user
    functions and stencils), or a :class:`~motionforce.constraints.Moving` (the class
    itself) of a compiled constraint on a :class:`~motionforce.constraints.FunctionMotion`
    (kind ``"motion"``: the motion's functions and stencil; the kernel gets the inner
    constraint's program, if it has one)."""
    from .constraints import FunctionConstraint, FunctionMotion, Moving
    from .constraints.function import D2_CENTER, STENCIL

    offsets = np.array([k for k, _, _ in STENCIL])
    if type(constraint) is FunctionConstraint:
        c = constraint
        return {
            "kind": "function",
            "h": c.function,
            "jacobian": c.jacobian_function,
            "time_derivative": c.time_derivative_function,
            "drift": c.drift_function,
            "m": c.dim,
            "stationary": c.is_stationary,
            "offsets": np.array(c.stencil_offsets),
            "weights": np.array(c.stencil_weights),
            "rotations": np.ascontiguousarray(c.stencil_rotations).ravel(),
            "drift_step": c.drift_step,
            "drift_offsets": offsets,
            "drift_weights": np.array([w for _, _, w in STENCIL]),
            "drift_center": D2_CENTER,
        }
    if type(constraint) is Moving and type(constraint.motion) is FunctionMotion:
        motion = constraint.motion
        return {
            "kind": "motion",
            "placement": motion.placement_function,
            "velocity": motion.velocity_function,
            "acceleration": motion.acceleration_function,
            "step": motion.step,
            "offsets": offsets,
            "first": np.array([w for _, w, _ in STENCIL]),
            "second": np.array([w for _, _, w in STENCIL]),
            "center": D2_CENTER,
        }
    return None
