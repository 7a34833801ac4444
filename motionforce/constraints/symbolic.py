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
``h_t``; everything with the drift), built once. :meth:`SymbolicConstraint.evaluate` and the
other methods evaluate them in CasADi's virtual machine through a preallocated buffer
(:meth:`casadi.Function.buffer`: no CasADi objects are created per call).

A compiled controller (``MotionForceController(..., compiled=True)``, or the default when
the kernel is built) does not call Python per step for this constraint: on first use,
:meth:`SymbolicConstraint.compiled_terms` generates C code for the all-terms function
(:class:`casadi.CodeGenerator`), compiles it with the C compiler Python was built with
(``sysconfig.get_config_var("CC")``, ``-O2 -shared -fPIC``) into a shared library and
loads it (:mod:`ctypes`); the compiled kernel then calls that C function directly
(``mf::GeneratedTerms`` in ``motionforce/_ext/constraints.hpp``). The library is cached under
``tempfile.gettempdir()/motionforce-<uid>/`` (a folder only the user can write), named by a
hash of the generated source and the compiler command, so a second process (or a copy of
the constraint) loads it without compiling. Without a C compiler, or when the build fails,
the controller calls this class back for its terms (the same numbers, slower) and says so
once with a :class:`~motionforce.errors.CompilationWarning` that gives the reason.

CasADi is an optional dependency (``pip install "motionforce[casadi]"``): this module
imports without it, and :class:`SymbolicConstraint` raises
:class:`~motionforce.errors.MissingDependencyError` with the command when it is missing.
"""

from __future__ import annotations

import atexit
import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import sysconfig
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .._validation import all_finite, as_vector
from ..errors import (
    CompilationError,
    ConstraintError,
    ConstraintOutputError,
    MissingDependencyError,
)
from .base import Constraint, ConstraintTerms, FloatArray
from .function import parse_unilateral

__all__ = ["CompiledTerms", "SymbolicConstraint"]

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


class CompiledTerms(NamedTuple):
    """The all-terms function of a :class:`SymbolicConstraint` as compiled C code.

    ``function`` is the address of the C function CasADi generated,
    ``int f(const double** arg, double** res, long long* iw, double* w, int mem)``: ``arg[0]``
    is ``x = [vec(R) (9, column-major), p (3), t, nu (6)]``, ``res[0]`` receives
    ``[h (m), G (6 m, row-major), h_t (m), drift (m)]`` (the layout of
    :attr:`SymbolicConstraint.function`); it returns nonzero on failure. ``work`` is the
    address of ``int f_work(long long* sz_arg, long long* sz_res, long long* sz_iw,
    long long* sz_w)``, the sizes of the work arrays ``arg``, ``res``, ``iw`` and ``w``.
    ``library`` is the loaded shared library (the addresses stay valid while it is
    referenced; the constraint keeps it) and ``path`` its file.
    """

    function: int
    work: int
    library: ctypes.CDLL
    path: Path


_FLAGS = ("-O2", "-shared", "-fPIC")
_C_NAME = "h_G_ht_drift"  # the all-terms function's name, hence its C symbol


def _c_compiler_command() -> str:
    """The C compiler command Python was built with (``sysconfig``'s ``CC``), or ``""``."""
    return str(sysconfig.get_config_var("CC") or "")


def _c_compiler() -> list[str]:
    """The C compiler command as arguments, or :class:`CompilationError` when there is none."""
    cmd = shlex.split(_c_compiler_command())
    if not cmd:
        raise CompilationError(
            "no C compiler: Python's build configuration names none (sysconfig CC is empty)"
        )
    if shutil.which(cmd[0]) is None:
        raise CompilationError(
            f"no C compiler: {cmd[0]!r} (sysconfig CC, the compiler Python was built with) is "
            "not on PATH; install it (e.g. apt install gcc)"
        )
    return cmd


_PRIVATE_DIR: list[Path] = []  # the fallback folder of this process (removed at exit)


def _cache_dir() -> Path:
    """A folder for the compiled libraries that only this user can write: under
    ``tempfile.gettempdir()``, or else a private folder of this process, removed at exit."""
    uid = os.getuid() if hasattr(os, "getuid") else 0
    d = Path(tempfile.gettempdir()) / f"motionforce-{uid}"
    try:
        d.mkdir(mode=0o700, exist_ok=True)
        st = d.lstat()
        safe = d.is_dir() and not d.is_symlink() and st.st_uid == uid and not st.st_mode & 0o022
    except OSError:
        safe = False
    if safe:
        return d
    if not _PRIVATE_DIR:
        _PRIVATE_DIR.append(Path(tempfile.mkdtemp(prefix="motionforce-")))
        atexit.register(shutil.rmtree, _PRIVATE_DIR[0], ignore_errors=True)
    return _PRIVATE_DIR[0]


def _build_library(source: str) -> Path:
    """The shared library compiled from the C ``source`` (from the cache when built before)."""
    cmd = _c_compiler()
    key = hashlib.sha256("\0".join([source, *cmd, *_FLAGS]).encode()).hexdigest()[:20]
    d = _cache_dir()
    lib = d / f"symbolic_{key}.so"
    if lib.is_file():
        return lib
    src = d / f"symbolic_{key}_{os.getpid()}.c"
    tmp = d / f"symbolic_{key}_{os.getpid()}.so.tmp"
    try:
        src.write_text(source)
        run = subprocess.run(
            [*cmd, *_FLAGS, str(src), "-o", str(tmp), "-lm"],
            capture_output=True,
            text=True,
            timeout=600,
        )
        if run.returncode != 0:
            tail = (run.stderr or run.stdout).strip().splitlines()[-3:]
            raise CompilationError(
                f"the C compiler {cmd[0]!r} failed (exit {run.returncode}): {' | '.join(tail)}"
            )
        os.replace(tmp, lib)  # atomic: another process may be building the same library
    except (OSError, subprocess.SubprocessError) as exc:
        raise CompilationError(f"the C build failed ({type(exc).__name__}: {exc})") from None
    finally:
        for f in (src, tmp):
            f.unlink(missing_ok=True)
    return lib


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
    (automatic differentiation; see the module docstring). The methods of this class
    evaluate them in CasADi's virtual machine. A compiled controller evaluates them inside
    its kernel as C code, generated by CasADi and built on first use with the C compiler
    Python was built with (:meth:`compiled_terms`); without a compiler it calls this class
    back for the terms each step and warns once (:class:`~motionforce.errors.CompilationWarning`).
    A planar workspace needs nothing special: the robot's task space selects the rows and
    columns (as for every constraint).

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
        # the C code of _f_all, compiled on first use (compiled_terms)
        self._compiled: CompiledTerms | None = None
        self._compile_failure: CompilationError | None = None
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

    # ---------------------------------------------------------------- C code
    def compiled_terms(self) -> CompiledTerms:
        """The all-terms function (:attr:`function`) as compiled C code, built on first call.

        CasADi generates the C code, the C compiler Python was built with compiles it
        (``-O2 -shared -fPIC``) into a shared library, cached by a hash of the source under
        ``tempfile.gettempdir()`` (see the module docstring), and :mod:`ctypes` loads it. The
        constraint keeps the library loaded; a pickled or copied constraint does not carry
        it and builds (or loads) it again on its first call. The compiled kernel of
        :class:`~motionforce.MotionForceController` calls this; it takes 0.1-1 s the first
        time in a process when the library is not cached.

        Returns:
            the function's address, its work-size function's address and the library
            (:class:`CompiledTerms`).

        Raises:
            CompilationError: there is no C compiler, the build failed or the library
                cannot be loaded (the message says which; a failure is remembered, so later
                calls raise at once). The constraint itself still works.
        """
        if self._compiled is not None:
            return self._compiled
        if self._compile_failure is not None:
            raise self._compile_failure
        try:
            self._compiled = self._build_compiled()
        except CompilationError as exc:
            self._compile_failure = exc
            raise
        return self._compiled

    def _build_compiled(self) -> CompiledTerms:
        ca = import_casadi()
        cg = ca.CodeGenerator(f"{_C_NAME}.c", {"with_header": False})
        cg.add(self._f_all)
        path = _build_library(cg.dump())
        try:
            lib = ctypes.CDLL(str(path))
            int_size = lib[f"{_C_NAME}_casadi_int_size"]
            real_size = lib[f"{_C_NAME}_casadi_real_size"]
            f, work = lib[_C_NAME], lib[f"{_C_NAME}_work"]
        except (OSError, AttributeError) as exc:
            raise CompilationError(f"cannot load the compiled library {path} ({exc})") from None
        int_size.restype = real_size.restype = ctypes.c_int
        if int_size() != 8 or real_size() != 8:
            raise CompilationError(
                f"the generated code uses a {int_size()}-byte casadi_int and a {real_size()}-byte "
                "casadi_real; the compiled kernel needs long long and double"
            )
        address = ctypes.cast(f, ctypes.c_void_p).value
        work_address = ctypes.cast(work, ctypes.c_void_p).value
        if not address or not work_address:
            raise CompilationError(f"the compiled library {path} has a null entry point")
        return CompiledTerms(int(address), int(work_address), lib, path)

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
        terms itself; :meth:`compiled_terms` gives it as compiled C code.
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
