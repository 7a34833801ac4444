"""The records of the constraint manifold: :class:`Partition`, :class:`ManifoldState`, and
the two rules that build them (:func:`choose_partition`, :func:`projectors_from_motion_jacobian`).

:class:`~motionforce.manifold.ConstraintManifold` computes them (Section 3 of the paper;
see :mod:`motionforce.manifold` for the equations); they are importable from there too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._small import inv_small
from ._validation import FloatArray
from .errors import SingularPartitionError

__all__ = [
    "ManifoldRow",
    "ManifoldState",
    "Partition",
    "StateLayout",
    "choose_partition",
    "projectors_from_motion_jacobian",
]


@dataclass(frozen=True)
class Partition:
    """Which velocity indices are independent (``q1``) and dependent (``q2``).

    Attributes:
        independent: indices into ``v`` of ``q1``, increasing, length ``l = nv - m``.
        dependent: indices into ``v`` of ``q2``, increasing, length ``m``.
    """

    independent: tuple[int, ...]
    dependent: tuple[int, ...]

    @property
    def l(self) -> int:  # noqa: E743 - the paper's name
        return len(self.independent)

    @property
    def m(self) -> int:
        return len(self.dependent)


def choose_partition(A: FloatArray, scale: float | None = None) -> Partition:
    """Pick the ``m`` dependent joints by column-pivoted QR (Businger-Golub) on ``A``.

    At each of the ``m`` steps the column of largest norm, after removing its components
    along the columns already chosen, becomes dependent: this maximises the volume spanned
    by ``A2`` greedily, a standard rank-revealing choice.

    Args:
        A: ``dh/dq``, shape (m, nv).
        scale: the size ``A`` has away from singularities (``|G|_F |J_E|_F``); a pivot
            below ``1e-12 * scale`` counts as zero. Default ``|A|_F`` (then only an exactly
            rank-deficient ``A`` is detected).

    Raises:
        SingularPartitionError: ``A`` does not have full row rank (the constraint gradients
            are dependent or the arm cannot move along some constraint direction).
    """
    A = np.asarray(A, dtype=float)
    m, n = A.shape
    R = A.copy()
    chosen: list[int] = []
    if scale is None:
        scale = float(np.linalg.norm(A))
    scale = max(float(scale), np.finfo(float).tiny)
    for _ in range(m):
        norms = np.einsum("ij,ij->j", R, R)
        norms[chosen] = -1.0
        j = int(np.argmax(norms))
        if norms[j] <= (1e-12 * scale) ** 2:
            raise SingularPartitionError(
                f"A = dh/dq (shape {A.shape}) has rank {len(chosen)} < m = {m}: no choice of "
                f"{m} dependent joints makes A2 invertible (the smallest remaining pivot is "
                f"{math.sqrt(max(float(norms[j]), 0.0)):.3g}, the size of A is {scale:.3g}). "
                "Either the constraint rows are dependent (e.g. two rows for the same plane, or "
                "parallel planes): remove the redundant rows; or the arm is at a singularity "
                "along a constraint direction (e.g. stretched out): start from a bent "
                "configuration or move the surface."
            )
        u = R[:, j] / np.sqrt(norms[j])
        R -= np.outer(u, u @ R)
        chosen.append(j)
    dep = tuple(sorted(chosen))
    ind = tuple(i for i in range(n) if i not in chosen)
    return Partition(independent=ind, dependent=dep)


def projectors_from_motion_jacobian(
    J: FloatArray, rtol: float = 1e-9
) -> tuple[FloatArray, FloatArray, int]:
    """``Pi_m`` and ``Pi_f`` from the motion Jacobian ``J`` by a rank-revealing SVD.

    ``Pi_m = U_r U_r'`` with ``r`` the number of singular values above ``rtol * s_max``;
    where ``J'J`` is invertible this is exactly ``J (J'J)^-1 J'`` (eqn 3.8). For a
    redundant arm (``J'J`` singular) it is still the orthogonal projector onto the range
    of ``J``. ``Pi_f = I - Pi_m`` (eqn 3.9).

    Returns:
        ``(Pi_m, Pi_f, rank)``.
    """
    J = np.asarray(J, dtype=float)
    k = J.shape[0]
    if J.size == 0:
        return np.zeros((k, k)), np.eye(k), 0
    U, s, _ = np.linalg.svd(J, full_matrices=False)
    r = int(np.sum(s > rtol * (s[0] if s.size else 0.0)))
    Ur = U[:, :r]
    Pm = Ur @ Ur.T
    return Pm, np.eye(k) - Pm, r


class ManifoldState:
    """All manifold terms at one ``(q, v, t)`` (shapes: m equations, k workspace, l = nv - m).

    A plain record (for speed in the control loop): treat it as read-only. The terms the
    control law builds from ``A``, ``A2^-1``, ``h_t`` and ``gamma`` (:attr:`A2inv`,
    :attr:`grad_g`, :attr:`J_g`, :attr:`gbar`, :attr:`accel_drift`, :attr:`Pi_f`) and
    :attr:`J` and :attr:`Pi_m` are computed on first read when the manifold did not pass
    them (properties, below).

    Attributes:
        t: time, s.
        h: constraint value (m,), zero on the manifold.
        G: ``dh/dchi`` (m, 6), ``LOCAL_WORLD_ALIGNED`` twist.
        G_w: workspace columns of ``G`` (m, k): constraint wrenches are ``G_w' lambda``.
        h_t: partial time derivative (m,).
        A: ``dh/dq = G J_E`` (m, nv).
        gamma: ``hddot - A qdd`` at the measured ``v`` (m,).
        partition: the ``q1``/``q2`` split used.
        conditioning: ``|A|_F |A2^-1|_F`` (>= 1), large near a singular partition.
        repartitioned: True if this evaluation changed the partition.
    """

    __slots__ = (
        "A",
        "G",
        "G_w",
        "_A2inv",
        "_J",
        "_J_E",
        "_J_g",
        "_Pi_f",
        "_Pi_m",
        "_accel",
        "_gbar",
        "_grad_g",
        "_layout",
        "conditioning",
        "gamma",
        "h",
        "h_t",
        "partition",
        "repartitioned",
        "t",
    )  # fmt: skip

    def __init__(
        self,
        t: float,
        h: FloatArray,
        G: FloatArray,
        G_w: FloatArray,
        h_t: FloatArray,
        A: FloatArray,
        gamma: FloatArray,
        partition: Partition,
        grad_g: FloatArray | None,
        J_g: FloatArray | None,
        gbar: FloatArray | None,
        accel_drift: FloatArray | None,
        J_E: FloatArray,
        Pi_f: FloatArray | None,
        conditioning: float,
        repartitioned: bool,
        A2inv: FloatArray | None = None,
        layout: StateLayout | None = None,
    ) -> None:
        """``J_E`` (k, nv) is the workspace Jacobian the terms were computed with (not
        modified afterwards: :class:`~motionforce.robot.RobotState` makes new arrays at each
        update); ``J = J_E J_g`` and ``Pi_m = I - Pi_f`` are built from it on first read.
        ``grad_g``, ``J_g``, ``gbar``, ``accel_drift``, ``Pi_f`` and ``A2inv`` may be None
        (built on first read; ``layout``, the partition's index arrays, is then needed for
        the first four)."""
        self.t = t
        self.h = h
        self.G = G
        self.G_w = G_w
        self.h_t = h_t
        self.A = A
        self.gamma = gamma
        self.partition = partition
        self._A2inv = A2inv
        self._grad_g = grad_g
        self._J_g = J_g
        self._gbar = gbar
        self._accel = accel_drift
        self._J_E = J_E
        self._J: FloatArray | None = None
        self._Pi_m: FloatArray | None = None
        self._Pi_f = Pi_f
        self._layout = layout
        self.conditioning = conditioning
        self.repartitioned = repartitioned

    def _lay(self) -> StateLayout:
        lay = self._layout
        if lay is None:
            lay = self._layout = StateLayout(self.partition, self.A.shape[1], False)
        return lay

    @property
    def A2inv(self) -> FloatArray:
        """``(dh/dq2)^-1`` (m, m) of :attr:`partition`."""
        inv = self._A2inv
        if inv is None:
            new = inv_small(self.A[:, self._lay().dep])
            if new is None:
                raise SingularPartitionError(
                    f"A2 = dh/dq2 is singular for the dependent joints {self.partition.dependent} "
                    "at this state; choose another partition."
                )
            self._A2inv = inv = new
        return inv

    @property
    def grad_g(self) -> FloatArray:
        """``-A2^-1 A1`` (m, l)."""
        grad = self._grad_g
        if grad is None:
            ind = self._lay().ind
            inv = self.A2inv
            if inv.shape[0] == 1:  # scalar A2: no small matrix products
                grad = self.A[:, ind] * (-float(inv[0, 0]))
            else:
                grad = -inv.dot(self.A[:, ind])
            self._grad_g = grad
        return grad

    @property
    def J_g(self) -> FloatArray:
        """``[I; grad g]`` in the model's joint order (nv, l) (eqn 3.5)."""
        J_g = self._J_g
        if J_g is None:
            lay = self._lay()
            J_g = lay.template.copy()
            J_g[lay.dep] = self.grad_g
            self._J_g = J_g
        return J_g

    @property
    def gbar(self) -> FloatArray:
        """``[0; dg/dt]`` in the model's joint order (nv,) (eqn 3.7'')."""
        gbar = self._gbar
        if gbar is None:
            lay = self._lay()
            gbar = np.zeros(lay.nv)
            if not lay.stationary:
                gbar[lay.dep] = self._dependent(self.h_t)
            self._gbar = gbar
        return gbar

    @property
    def accel_drift(self) -> FloatArray:
        """``Jdot_g qd1 + d gbar/dt`` (nv,): ``qdd = J_g qdd1 + accel_drift``."""
        acc = self._accel
        if acc is None:
            lay = self._lay()
            acc = np.zeros(lay.nv)
            acc[lay.dep] = self._dependent(self.gamma)
            self._accel = acc
        return acc

    def _dependent(self, x: FloatArray) -> FloatArray:
        """``-A2^-1 x`` (m,)."""
        inv = self.A2inv
        if inv.shape[0] == 1:
            return np.array([-float(inv[0, 0]) * float(x[0])])
        out: FloatArray = -inv.dot(x)
        return out

    @property
    def Pi_f(self) -> FloatArray:
        """Force-subspace projector ``I - Pi_m`` (k, k) (eqn 3.9): the projector on the span
        of the constraint wrenches ``G_w'``; equal to ``I - J (J'J)^-1 J'`` whenever ``J``
        has rank ``k - m`` (see :func:`projectors_from_motion_jacobian`)."""
        P = self._Pi_f
        if P is None:
            G_w = self.G_w
            if G_w.shape[0] == 1:
                g0 = G_w[0]
                P = np.multiply.outer(g0, g0 * (1.0 / float(g0.dot(g0))))
            else:
                gram_inv = inv_small(G_w.dot(G_w.T))
                if gram_inv is None:  # (G_w rank deficient: LAPACK says so)
                    P = G_w.T.dot(np.linalg.solve(G_w.dot(G_w.T), G_w))
                else:
                    P = G_w.T.dot(gram_inv.dot(G_w))
            self._Pi_f = P
        return P

    @property
    def J(self) -> FloatArray:
        """``J_E J_g`` (k, l) (eqn 3.6)."""
        if self._J is None:
            self._J = self._J_E.dot(self.J_g)
        return self._J

    @property
    def Pi_m(self) -> FloatArray:
        """Motion-subspace projector ``I - Pi_f`` (k, k) (eqn 3.8)."""
        if self._Pi_m is None:
            self._Pi_m = np.eye(self.Pi_f.shape[0]) - self.Pi_f
        return self._Pi_m

    def q1(self, v_or_q_tangent: FloatArray) -> FloatArray:
        """The ``q1`` components of a velocity-sized vector."""
        return np.asarray(v_or_q_tangent)[list(self.partition.independent)]


class ManifoldRow:
    """The manifold terms of a one-equation constraint (``m = 1``) at one ``(q, v, t)``,
    its scalars as Python floats: what
    :meth:`~motionforce.manifold.ConstraintManifold.evaluate_row` returns and the Python
    law's ``m = 1`` step reads. A plain record: treat it as read-only.

    Attributes:
        t: time, s. h: constraint value. h_t: ``dh/dt``. gamma: ``hddot - A qdd``.
        G: ``dh/dchi`` (6,), ``LOCAL_WORLD_ALIGNED`` twist. G_w: its workspace entries
            (k,); gg: ``G . G``.
        A: ``dh/dq = G J_E`` (nv,). partition: the ``q1``/``q2`` split; dep: its dependent
            index. conditioning, repartitioned: as in :class:`ManifoldState`.
        layout: the partition's :class:`StateLayout`; J_E: the workspace Jacobian (k, nv)
            the terms were computed with.
    """

    __slots__ = (
        "A", "G", "G_w", "J_E", "_ms", "conditioning", "dep", "gamma", "gg", "h", "h_t",
        "layout", "partition", "repartitioned", "t",
    )  # fmt: skip

    def __init__(
        self,
        t: float,
        h: float,
        G: FloatArray,
        G_w: FloatArray,
        h_t: float,
        A: FloatArray,
        gamma: float,
        gg: float,
        partition: Partition,
        conditioning: float,
        repartitioned: bool,
        layout: StateLayout,
        J_E: FloatArray,
    ) -> None:
        self.t, self.h, self.G, self.G_w, self.h_t = t, h, G, G_w, h_t
        self.A, self.gamma, self.gg = A, gamma, gg
        self.partition, self.dep = partition, partition.dependent[0]
        self.conditioning, self.repartitioned = conditioning, repartitioned
        self.layout, self.J_E = layout, J_E
        self._ms: ManifoldState | None = None

    def manifold_state(self) -> ManifoldState:
        """The same terms as a :class:`ManifoldState` (built on the first call)."""
        ms = self._ms
        if ms is None:
            ms = self._ms = ManifoldState(
                self.t, np.array([self.h]), self.G[None, :], self.G_w[None, :],
                np.array([self.h_t]), self.A[None, :], np.array([self.gamma]), self.partition,
                None, None, None, None, self.J_E, None, self.conditioning, self.repartitioned,
                None, self.layout,
            )  # fmt: skip
        return ms


class StateLayout:
    """The index arrays of one partition (read-only; built once per partition by
    :class:`~motionforce.manifold.ConstraintManifold`).

    Attributes:
        ind, dep: the independent and dependent velocity indices (int arrays).
        template: ``J_g`` with ``grad g = 0`` (nv, l): the identity rows of ``q1``.
        nv: number of velocities; stationary: the surface does not move (``gbar = 0``).
    """

    __slots__ = ("dep", "ind", "nv", "stationary", "template")

    def __init__(self, partition: Partition, nv: int, stationary: bool) -> None:
        self.ind = np.array(partition.independent, dtype=np.intp)
        self.dep = np.array(partition.dependent, dtype=np.intp)
        self.template = np.zeros((nv, len(partition.independent)))
        self.template[self.ind, np.arange(self.ind.size)] = 1.0
        for arr in (self.ind, self.dep, self.template):
            arr.flags.writeable = False
        self.nv = nv
        self.stationary = stationary
