"""The record of one simulation: :class:`SimulationLog` and its CSV export.

One row per logged instant; every simulator of the package returns one
(:class:`~motionforce.Simulator`, and :class:`~motionforce.plants.mujoco.MujocoPlant`, whose
``MujocoLog`` subclasses it). Shapes, units and frames per
:mod:`motionforce.conventions`; the wrench is the one the end-effector exerts ON the surface.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validation import FloatArray
from .conventions import AXES

__all__ = ["LogBuffer", "SimulationLog", "logged_rows"]


@dataclass
class SimulationLog:
    """Arrays of one simulation, one row per logged instant.

    Attributes:
        t: (N,) s.
        q: (N, nq); v: (N, nv); tau: (N, nv) applied torque.
        wrench: (N, k) contact wrench ``omega_c`` (ON the surface) with the applied torque.
        wrench_measured: (N, k) what the controller was given (sampled mode: at the sample
            instant, before the new torque; continuous mode: equal to ``wrench``).
        wrench_desired: (N, k) ``Pi_f omega_cD`` at the actual pose.
        e, e_dot, integral: (N, l) motion error, its rate, ``int e`` (eqn 4.18).
        lam: (N, m) constraint multipliers (``omega_c = G' lambda``).
        h: (N, m) constraint residual; hdot: (N, m) its rate.
        motion_leak: (N,) ``|J' omega_c|`` (zero for a stiff contact, eqn 3.7).
        position: (N, 3) end-effector origin, m.
        dependent: (N, m) velocity indices of ``q2`` (changes when re-partitioned).
        saturated: (N, nv) True where ``|tau|`` exceeded the plant's effort limit.
        workspace: workspace axis names; joint_names: the plant's joints.

    Contact figures (optional: None when a simulator does not record them; the package's
    :class:`~motionforce.Simulator` always does):

    Attributes:
        in_contact: (N,) bool, True where the tool had an acting contact: a compliant
            surface row pressing, or a rigid one not pulling (same meaning as the MuJoCo
            plant's).
        penetration: (N,) deepest first-order penetration ``-h_i / |dh_i/dp|`` of the tool
            into a surface row, m (negative: apart; ``-inf``: no surface row).
        normal_force: (N,) total pressing force over the surface rows, N.
        friction: (N, k) the friction part of ``wrench`` (ON the surface), or None without
            a friction model.
        lift_offs: compliant surface rows that stopped pressing during the run (counted at
            every integration step, not only at logged rows).
        compliant: True when the contact was a ``CompliantContact``.
    """

    t: FloatArray
    q: FloatArray
    v: FloatArray
    tau: FloatArray
    wrench: FloatArray
    wrench_measured: FloatArray
    wrench_desired: FloatArray
    e: FloatArray
    e_dot: FloatArray
    integral: FloatArray
    lam: FloatArray
    h: FloatArray
    hdot: FloatArray
    motion_leak: FloatArray
    position: FloatArray
    dependent: FloatArray
    saturated: FloatArray
    workspace: tuple[str, ...] = field(default=AXES)
    joint_names: tuple[str, ...] = ()
    in_contact: FloatArray | None = None
    penetration: FloatArray | None = None
    normal_force: FloatArray | None = None
    friction: FloatArray | None = None
    lift_offs: int = 0
    compliant: bool = False

    @property
    def saturation_count(self) -> int:
        """Number of logged instants where at least one joint torque hit its limit."""
        return int(np.count_nonzero(np.any(self.saturated, axis=1)))

    @property
    def force_error(self) -> FloatArray:
        """``wrench_desired - wrench`` (N, k)."""
        return self.wrench_desired - self.wrench

    def columns(self) -> dict[str, FloatArray]:
        """Named 1-D columns, in CSV order.

        Leading columns: ``t, q1..qn, dq1..dqn, tau1..taun``, the measured wrench
        ``f<axis>`` (``fx, fy, fz`` for forces, ``mx, my, mz`` for moments), the desired
        wrench ``fd<axis>`` / ``md<axis>``, then ``e, de, int_e`` (numbered ``e1, ...`` when
        ``l > 1``), then ``h``, ``lambda`` and ``motion_leak``. With a compliant contact:
        ``in_contact`` (0/1), ``penetration`` and ``normal_force``; with friction, the
        friction wrench ``friction_<f-name>`` (e.g. ``friction_fx``).
        """
        cols: dict[str, FloatArray] = {"t": self.t}
        nq, nv = self.q.shape[1], self.v.shape[1]
        for i in range(nq):
            cols[f"q{i + 1}"] = self.q[:, i]
        for i in range(nv):
            cols[f"dq{i + 1}"] = self.v[:, i]
        for i in range(nv):
            cols[f"tau{i + 1}"] = self.tau[:, i]
        names = [("f" + a) if not a.startswith("r") else ("m" + a[1]) for a in self.workspace]
        for j, n in enumerate(names):
            cols[n] = self.wrench_measured[:, j]
        for j, n in enumerate(names):
            cols[n[0] + "d" + n[1:]] = self.wrench_desired[:, j]
        l = self.e.shape[1]  # noqa: E741
        sfx = [""] if l == 1 else [str(i + 1) for i in range(l)]
        for i, s in enumerate(sfx):
            cols["e" + s] = self.e[:, i]
        for i, s in enumerate(sfx):
            cols["de" + s] = self.e_dot[:, i]
        for i, s in enumerate(sfx):
            cols["int_e" + s] = self.integral[:, i]
        m = self.h.shape[1]
        for i in range(m):
            cols["h" if m == 1 else f"h{i + 1}"] = self.h[:, i]
        for i in range(m):
            cols["lambda" if m == 1 else f"lambda{i + 1}"] = self.lam[:, i]
        cols["motion_leak"] = self.motion_leak
        if self.compliant:
            for name in ("in_contact", "penetration", "normal_force"):
                value = getattr(self, name)
                if value is not None:
                    cols[name] = np.asarray(value, dtype=float)
        if self.friction is not None:
            for j, n in enumerate(names):
                cols["friction_" + n] = self.friction[:, j]
        return cols

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`columns` as CSV with a header row (full float precision)."""
        cols = self.columns()
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(list(cols))
            data = np.column_stack(list(cols.values()))
            for row in data:
                w.writerow([repr(float(x)) for x in row])


class LogBuffer:
    """The log arrays of one run, allocated once and filled one row at a time.

    Used by the simulators (:class:`~motionforce.Simulator` and the plants of
    :mod:`motionforce.plants`); :meth:`to_log` returns the rows written so far.
    """

    __slots__ = (  # noqa: RUF023 - in SimulationLog's order
        "row",
        "t",
        "q",
        "v",
        "tau",
        "wrench",
        "wrench_measured",
        "wrench_desired",
        "e",
        "e_dot",
        "integral",
        "lam",
        "h",
        "hdot",
        "motion_leak",
        "position",
        "dependent",
        "saturated",
        "in_contact",
        "penetration",
        "normal_force",
        "friction",
    )

    def __init__(
        self,
        rows: int,
        nq: int,
        nv: int,
        k: int,
        l: int,  # noqa: E741
        m: int,
        m_dep: int,
        *,
        friction: bool = False,
    ) -> None:
        self.row = 0
        self.t = np.zeros(rows)
        self.q = np.zeros((rows, nq))
        self.v = np.zeros((rows, nv))
        self.tau = np.zeros((rows, nv))
        self.wrench = np.zeros((rows, k))
        self.wrench_measured = np.zeros((rows, k))
        self.wrench_desired = np.zeros((rows, k))
        self.e = np.zeros((rows, l))
        self.e_dot = np.zeros((rows, l))
        self.integral = np.zeros((rows, l))
        self.lam = np.zeros((rows, m))
        self.h = np.zeros((rows, m))
        self.hdot = np.zeros((rows, m))
        self.motion_leak = np.zeros(rows)
        self.position = np.zeros((rows, 3))
        self.dependent = np.zeros((rows, m_dep))
        self.saturated = np.zeros((rows, nv), dtype=bool)
        self.in_contact = np.zeros(rows, dtype=bool)
        self.penetration = np.zeros(rows)
        self.normal_force = np.zeros(rows)
        self.friction = np.zeros((rows, k)) if friction else None

    def arrays(self) -> list[Any]:
        """The log's arrays in the order of ``__slots__`` after ``row`` (``friction`` None
        when not kept): a compiled Simulator stage binds them and writes its rows itself."""
        return [getattr(self, name) for name in self.__slots__[1:]]

    def write(
        self,
        t: float,
        q: FloatArray,
        v: FloatArray,
        tau: FloatArray,
        wrench: FloatArray,
        measured: FloatArray,
        desired: FloatArray,
        e: FloatArray,
        e_dot: FloatArray,
        integral: FloatArray,
        lam: FloatArray,
        h: FloatArray,
        hdot: FloatArray,
        motion_leak: float,
        position: FloatArray,
        dependent: Any,
        saturated: Any,
        summary: Any,
    ) -> None:
        """Write the next row (``dependent`` None: keep the row's default; ``summary``:
        ``(in_contact, penetration, normal_force, friction)``, e.g. a
        :class:`~motionforce.plants.contact_dynamics.ContactSummary`)."""
        i = self.row
        self.row = i + 1
        self.t[i], self.q[i], self.v[i], self.tau[i] = t, q, v, tau
        self.wrench[i], self.wrench_measured[i], self.wrench_desired[i] = wrench, measured, desired
        self.e[i], self.e_dot[i], self.integral[i], self.lam[i] = e, e_dot, integral, lam
        self.h[i], self.hdot[i], self.motion_leak[i], self.position[i] = (
            h,
            hdot,
            motion_leak,
            position,
        )
        if dependent is not None:
            self.dependent[i] = dependent
        self.saturated[i] = saturated
        in_contact, penetration, normal_force, friction = summary
        self.in_contact[i], self.penetration[i], self.normal_force[i] = (
            in_contact, penetration, normal_force,
        )  # fmt: skip
        if self.friction is not None:
            self.friction[i] = friction

    def to_log(
        self,
        workspace: tuple[str, ...],
        joint_names: tuple[str, ...],
        *,
        lift_offs: int = 0,
        compliant: bool = False,
    ) -> SimulationLog:
        """The :class:`SimulationLog` of the rows written so far (views, not copies)."""
        n = self.row
        return SimulationLog(
            t=self.t[:n],
            q=self.q[:n],
            v=self.v[:n],
            tau=self.tau[:n],
            wrench=self.wrench[:n],
            wrench_measured=self.wrench_measured[:n],
            wrench_desired=self.wrench_desired[:n],
            e=self.e[:n],
            e_dot=self.e_dot[:n],
            integral=self.integral[:n],
            lam=self.lam[:n],
            h=self.h[:n],
            hdot=self.hdot[:n],
            motion_leak=self.motion_leak[:n],
            position=self.position[:n],
            dependent=self.dependent[:n],
            saturated=self.saturated[:n],
            workspace=workspace,
            joint_names=joint_names,
            in_contact=self.in_contact[:n],
            penetration=self.penetration[:n],
            normal_force=self.normal_force[:n],
            friction=None if self.friction is None else self.friction[:n],
            lift_offs=lift_offs,
            compliant=compliant,
        )


def logged_rows(n: int, every: int) -> int:
    """Rows kept of steps ``0..n`` when logging every ``every``-th step and the last one."""
    return n // every + 1 + (1 if n % every else 0)
