"""A user surface written once with CasADi symbols, with exact derivatives (eqns 3.1, 3.1').

The user writes ``h(p, R, t)`` with CasADi operations, where ``p`` is the end-effector
origin (3, m, world frame), ``R`` its rotation (3 x 3, columns the end-effector axes in
world axes) and ``t`` the time (s)::

    import casadi as ca
    from motionforce.constraints import SymbolicConstraint

    a, k, z0 = 0.02, 15.0, 0.4
    floor = SymbolicConstraint(lambda p, R, t: p[2] - z0 - a * ca.sin(k * p[0]), name="floor")

At construction, automatic differentiation gives the exact terms of
:mod:`motionforce.constraints.base` as CasADi expressions, with ``X = (p, vec R, t)``,
``J = dh/dX`` and the twist ``nu = [v; omega]``:

* ``G = [dh/dp,  dh/dvec(R) B(R)]`` with ``B`` the 9 x 3 matrix of columns
  ``vec([e_k]x R)`` (``R`` moves as ``exp(s [omega]x) R``, so ``dR/ds = [omega]x R``);
* ``h_t = dh/dt``;
* ``drift = d^2/ds^2 h(p + s v, exp(s [omega]x) R, t + s)`` at ``s = 0``
  ``= Xdot' H Xdot + J Xddot`` with ``Xdot = (v, vec([omega]x R), 1)``,
  ``Xddot = (0, vec([omega]x^2 R), 0)`` and ``H`` the Hessian of ``h`` in ``X``
  (two forward-mode products, :func:`casadi.jtimes`, not a full Hessian).

These are compiled into three :class:`casadi.Function` objects (value; value, ``G`` and
``h_t``; everything with the drift), built once. Each call evaluates one of them in
CasADi's virtual machine through a preallocated buffer (:meth:`casadi.Function.buffer`:
the inputs are written into one numpy vector, the outputs read from another; no CasADi
objects are created per call). C code generation is not used: measured, the virtual
machine evaluates all the terms of the sine floor in 0.6 us and of a tool-tip ellipsoid
(200 instructions) in 1.1 us, against 0.4 us for the same functions generated as C and
compiled with ``gcc -O2``; the Python around the call (reading the placement, checking
and returning the terms) costs more than the difference, so a compiled kernel (a compiler
at run time, a cache and its invalidation) would not pay for itself here. The CasADi
functions are the natural input of a future compiled control law.

CasADi is an optional dependency (``pip install "motionforce[casadi]"``): this module
imports without it, and :class:`SymbolicConstraint` raises
:class:`~motionforce.errors.MissingDependencyError` with the command when it is missing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import all_finite, as_vector
from ..errors import ConstraintError, ConstraintOutputError, MissingDependencyError
from .base import Constraint, ConstraintTerms, FloatArray
from .function import parse_unilateral

__all__ = ["SymbolicConstraint"]

INSTALL_HINT = 'pip install "motionforce[casadi]" (or pip install "casadi>=3.6")'


def import_casadi() -> Any:
    """The ``casadi`` module, or :class:`MissingDependencyError` with the pip command."""
    try:
        import casadi  # type: ignore[import-untyped,import-not-found,unused-ignore]
    except ImportError as exc:
        raise MissingDependencyError(
            f"SymbolicConstraint needs CasADi ({exc}); install it with {INSTALL_HINT}, or "
            "use FunctionConstraint (finite differences) instead."
        ) from None
    return casadi


def _skew(ca: Any, w: Any) -> Any:
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0)
    )


def _describe(fn: Any) -> str:
    name = getattr(fn, "__name__", None)
    return str(name) if name and name != "<lambda>" else "h"


class SymbolicConstraint(Constraint):
    """A constraint ``h(p, R, t) = 0`` written with CasADi symbols; exact ``G``, ``h_t``, drift.

    Args:
        h: ``h(p, R, t)`` built from CasADi operations (``casadi.sin``, ``casadi.sqrt``,
            ``casadi.dot``, ``casadi.mtimes``, ``@``, indexing ``p[0]``, ``R[:, 2]``...; numpy
            functions such as ``np.sin`` do not accept symbols). ``p``: the end-effector
            origin, a 3 x 1 ``casadi.SX`` (m, world frame); ``R``: its rotation, 3 x 3
            (world axes); ``t``: the time (s). It returns the ``m`` values: a scalar, a
            list of expressions or a column/row vector. Surface rows must be positive in
            free space (see :mod:`motionforce.constraints.base`). ``h`` is called once, at
            construction.
        m: optional, the number of equations, checked against what ``h`` returns.
        unilateral: per-row surface flags (a sequence of m bools, or one bool for all);
            default all True.
        name: the name used in messages (default: the function's ``__name__``).

    ``is_stationary`` is True when ``h`` does not depend on ``t``. The terms are exact
    (automatic differentiation; see the module docstring), evaluated by a compiled CasADi
    function per call. A planar workspace needs nothing special: the robot's task space
    selects the rows and columns (as for every constraint).

    Raises:
        MissingDependencyError: CasADi is not installed (the message gives the pip command).
        ConstraintError: ``h`` is not callable, fails on symbols, returns something that is
            not a vector of expressions, uses symbols other than ``p``, ``R`` and ``t``, has
            a row that does not depend on the pose, or a bad ``m`` / ``unilateral``.
        ConstraintOutputError: (at evaluation) a term is NaN or inf at the given pose (e.g.
            ``sqrt`` of a negative number); the message names the term and the pose.
    """

    def __init__(
        self,
        h: Callable[[Any, Any, Any], Any],
        *,
        m: int | None = None,
        unilateral: bool | Sequence[bool] | None = None,
        name: str | None = None,
    ) -> None:
        if not callable(h):
            raise ConstraintError(
                f"SymbolicConstraint h must be a callable h(p, R, t), got {type(h).__name__} "
                f"({h!r:.80}). Pass a function (a def or a lambda) that builds the values from "
                "the CasADi symbols p (3), R (3 x 3) and t."
            )
        ca = import_casadi()
        self._name = name if name is not None else _describe(h)
        p = ca.SX.sym("p", 3)
        r = ca.SX.sym("R", 9)  # vec(R), column-major
        t = ca.SX.sym("t")
        R = ca.reshape(r, 3, 3)
        try:
            out = h(p, R, t)
        except Exception as exc:  # the user's function: any failure is reported as such
            raise ConstraintError(
                f"SymbolicConstraint h ({self._name}) failed on CasADi symbols "
                f"({type(exc).__name__}: {exc}). Write h(p, R, t) with CasADi operations "
                "(casadi.sin, casadi.sqrt, casadi.dot, casadi.mtimes or @, p[0], R[:, 2]); "
                "numpy functions such as np.sin do not accept symbols."
            ) from None
        expr = self._as_column(ca, out)
        n = int(expr.numel())
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, np.integer))):
            raise ConstraintError(
                f"SymbolicConstraint m must be a positive int or None, got {m!r}. Pass the "
                "number of values h returns, or omit it."
            )
        if m is not None and int(m) != n:
            raise ConstraintError(
                f"SymbolicConstraint h ({self._name}) returns {n} values but m={m!r}; return "
                "one value per constraint equation, or fix m."
            )
        X = ca.vertcat(r, p, t)
        self._check_symbols(ca, expr, X)
        pose = ca.vertcat(r, p)
        for i in range(n):
            if ca.depends_on(expr[i], pose):
                continue
            if expr[i].is_constant():
                raise ConstraintError(
                    f"SymbolicConstraint h ({self._name}) row {i} is the constant "
                    f"{float(ca.DM(expr[i]))!r}, not an expression of p, R, t. Build it with "
                    "CasADi operations (casadi.sin, casadi.sqrt, ...): math and numpy "
                    "functions turn a symbol into a number (math.sin gives nan)."
                )
            raise ConstraintError(
                f"SymbolicConstraint h ({self._name}) row {i} does not depend on the pose "
                f"p, R (it is {expr[i]}): its G row is zero, so it constrains nothing and "
                "the partition would be singular. Remove the row."
            )
        self._m = n
        self._stationary = not bool(ca.depends_on(expr, t))
        self._unilateral = parse_unilateral(unilateral, n, "SymbolicConstraint")
        self._expression = str(expr) if n == 1 else str(expr.T)
        self._compile(ca, expr, X)

    def _compile(self, ca: Any, expr: Any, X: Any) -> None:
        """The exact terms of ``h = expr(X)``, ``X = [vec R, p, t]`` (SX), by automatic
        differentiation, as CasADi functions writing into preallocated buffers."""
        n = self._m
        R = ca.reshape(X[0:9], 3, 3)
        J = ca.jacobian(expr, X)  # n x 13, columns [vec R, p, t]
        B = ca.horzcat(*[ca.vec(_skew(ca, ca.DM(np.eye(3)[:, k])) @ R) for k in range(3)])
        G = ca.horzcat(J[:, 9:12], ca.mtimes(J[:, 0:9], B))
        h_t = J[:, 12]
        nu = ca.SX.sym("nu", 6)
        W = _skew(ca, nu[3:])
        WR = ca.mtimes(W, R)
        xdot = ca.vertcat(ca.vec(WR), nu[:3], 1)
        xddot = ca.vertcat(ca.vec(ca.mtimes(W, WR)), ca.DM.zeros(3), 0)
        Y = ca.SX.sym("y", 13)
        quadratic = ca.substitute(ca.jtimes(ca.jtimes(expr, X, Y), X, Y), Y, xdot)
        drift = quadratic + ca.mtimes(J, xddot)
        G_rows = ca.vec(G.T)  # row-major G, so numpy reads it as reshape(m, 6)
        # dense outputs: the buffers receive every entry, structural zeros included
        dense = ca.densify
        self._f_value = ca.Function("h", [X], [dense(expr)])
        self._f_first = ca.Function("h_G_ht", [X], [dense(ca.vertcat(expr, G_rows, h_t))])
        self._f_all = ca.Function(
            "h_G_ht_drift", [ca.vertcat(X, nu)], [dense(ca.vertcat(expr, G_rows, h_t, drift))]
        )
        # ---- preallocated buffers: x = [vec R (9), p (3), t, nu (6)]; the outputs
        self._x = np.zeros(19)
        self._pose = self._x[:12].reshape(4, 3).T  # a 3 x 4 view: [R | p], column-major
        self._out_value = np.zeros(n)
        self._out_first = np.zeros(8 * n)
        self._out_all = np.zeros(9 * n)
        self._buffers: list[Any] = []  # kept alive: they hold the pointers to x and out
        self._eval_value = self._bind(self._f_value, self._x[:13], self._out_value)
        self._eval_first = self._bind(self._f_first, self._x[:13], self._out_first)
        self._eval_all = self._bind(self._f_all, self._x, self._out_all)

    # ---------------------------------------------------------------- pickling
    def __getstate__(self) -> dict[str, Any]:
        """What a copy in another process needs (e.g. a Dask worker): ``h`` as CasADi's
        serialized function, and the settings. The derivatives are rebuilt on load."""
        return {
            "h": self._f_value.serialize(),
            "m": self._m,
            "unilateral": self._unilateral,
            "name": self._name,
            "stationary": self._stationary,
            "expression": self._expression,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        ca = import_casadi()
        f = ca.Function.deserialize(state["h"])
        self._m = int(state["m"])
        self._unilateral = tuple(state["unilateral"])
        self._name = str(state["name"])
        self._stationary = bool(state["stationary"])
        self._expression = str(state["expression"])
        X = ca.SX.sym("x", 13)
        self._compile(ca, f(X), X)

    def _bind(self, f: Any, x: FloatArray, out: FloatArray) -> Callable[[], None]:
        """``f`` reading ``x`` and writing ``out`` in place: a call without arguments."""
        buf, call = f.buffer()
        buf.set_arg(0, x.data)
        buf.set_res(0, out.data)
        self._buffers.append(buf)
        fn: Callable[[], None] = call
        return fn

    def _as_column(self, ca: Any, out: Any) -> Any:
        """What ``h`` returned, as a column ``casadi.SX``, or :class:`ConstraintError`."""
        try:
            if isinstance(out, (list, tuple)):
                expr = ca.vertcat(*[ca.SX(v) for v in out]) if out else ca.SX(0, 1)
            elif isinstance(out, np.ndarray) and out.dtype == object:
                expr = ca.vertcat(*[ca.SX(v) for v in out.ravel()])
            else:
                expr = ca.SX(out)
        except Exception as exc:  # not convertible: e.g. a string, an MX, a dict
            raise ConstraintError(
                f"SymbolicConstraint h ({self._name}) must return CasADi expressions (a scalar, "
                f"a list or a vector), got {type(out).__name__} ({out!r:.80}; {exc}). Build the "
                "values from the symbols p, R, t with CasADi operations."
            ) from None
        if expr.numel() == 0 or min(expr.shape) != 1:
            raise ConstraintError(
                f"SymbolicConstraint h ({self._name}) must return a scalar or a vector of m >= 1 "
                f"values, got shape {expr.shape}. Return e.g. ca.vertcat(h1, h2) or [h1, h2]."
            )
        return expr if expr.shape[1] == 1 else expr.T

    def _check_symbols(self, ca: Any, expr: Any, X: Any) -> None:
        ours = [X[i] for i in range(X.numel())]
        foreign = [str(s) for s in ca.symvar(expr) if not any(ca.is_equal(s, o) for o in ours)]
        if foreign:
            raise ConstraintError(
                f"SymbolicConstraint h ({self._name}) uses the symbol(s) {', '.join(foreign)}, "
                "which are not p, R or t: replace them by numbers (the surface's parameters "
                "are constants; build one SymbolicConstraint per parameter value)."
            )

    # ---------------------------------------------------------------- properties
    @property
    def name(self) -> str:
        """The name used in messages."""
        return self._name

    @property
    def expression(self) -> str:
        """The CasADi expression of ``h`` as text."""
        return self._expression

    @property
    def function(self) -> Any:
        """The compiled terms, a :class:`casadi.Function` of one input, one output.

        Input (19): ``[vec(R) (9, column-major), p (3), t, nu (6)]``; output (``9 m``):
        ``[h (m), G (6 m, row-major), h_t (m), drift (m)]``. For code that evaluates the
        terms itself (e.g. a compiled control law: ``function.generate()`` writes C).
        """
        return self._f_all

    @property
    def dim(self) -> int:
        return self._m

    @property
    def unilateral(self) -> tuple[bool, ...]:
        return self._unilateral

    @property
    def is_stationary(self) -> bool:
        return self._stationary

    # ---------------------------------------------------------------- evaluation
    def _load(self, placement: pin.SE3, t: float) -> None:
        self._pose[...] = placement.homogeneous[:3]
        self._x[12] = t

    def _checked(
        self, out: FloatArray, terms: tuple[str, ...], placement: pin.SE3, t: float
    ) -> FloatArray:
        """A copy of ``out``, or :class:`ConstraintOutputError` naming the non-finite term."""
        if all_finite(out):
            return out.copy()
        m = self._m
        sizes = {"h": m, "G": 6 * m, "h_t": m, "drift": m}
        start = 0
        for term in terms:
            part = out[start : start + sizes[term]]
            if not all_finite(part):
                break
            start += sizes[term]
        speed = f", twist {self._x[13:].tolist()}" if "drift" in terms else ""
        raise ConstraintOutputError(
            f"SymbolicConstraint {self._name}: {term} is not finite ({part.tolist()}) at "
            f"translation {np.asarray(placement.translation).tolist()}, t={t!r}{speed}. The "
            "expression is outside its domain there (a division by zero, sqrt or log of a "
            "negative number); keep the end-effector where h is defined, or rewrite h."
        )

    def value(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        self._load(placement, t)
        self._eval_value()
        return self._checked(self._out_value, ("h",), placement, t)

    def _first(self, placement: pin.SE3, t: float) -> FloatArray:
        self._load(placement, t)
        self._eval_first()
        return self._checked(self._out_first, ("h", "G", "h_t"), placement, t)

    def jacobian(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        m = self._m
        G: FloatArray = self._first(placement, t)[m : 7 * m].reshape(m, 6)
        return G

    def time_derivative(self, placement: pin.SE3, t: float = 0.0) -> FloatArray:
        m = self._m
        return self._first(placement, t)[7 * m :]

    def drift(self, placement: pin.SE3, t: float, twist: FloatArray) -> FloatArray:
        return self.evaluate(placement, t, twist).drift

    def evaluate(self, placement: pin.SE3, t: float, twist: FloatArray) -> ConstraintTerms:
        nu = as_vector(twist, 6, "twist")
        self._load(placement, t)
        self._x[13:] = nu
        self._eval_all()
        out = self._checked(self._out_all, ("h", "G", "h_t", "drift"), placement, t)
        m = self._m
        return ConstraintTerms(
            h=out[:m], G=out[m : 7 * m].reshape(m, 6), h_t=out[7 * m : 8 * m], drift=out[8 * m :]
        )

    def __repr__(self) -> str:
        return f"SymbolicConstraint({self._name}: {self._expression}, m={self._m})"
