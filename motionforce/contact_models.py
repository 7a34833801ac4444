"""Contact models of the package's plant: rigid or compliant normal contact, and friction.

Typed, validated records given to :class:`~motionforce.Simulator` (``contact=``,
``friction=``) and :class:`~motionforce.plants.pinocchio.PinocchioPlant`. Units SI, frames
per :mod:`motionforce.conventions`; the surface sign convention (``h_i > 0`` in free space,
gradient out of the surface) is that of :mod:`motionforce.constraints.base`.

* :class:`RigidContact` (the default): every constraint row is a holonomic constraint held
  exactly by a multiplier (the KKT plant of :mod:`motionforce.simulation`). The contact is
  bilateral in the dynamics; a pull on a surface row is reported (``contact_check``).
* :class:`CompliantContact`: each *surface* (unilateral) row is a Kelvin-Voigt spring-damper
  along its normal, ``F_i = max(0, k d_i + c d_i')`` where the tool touches (``d_i > 0``),
  with the first-order penetration ``d_i = -h_i / |grad h_i|`` (m), and ``F_i = 0`` above
  the surface (``d_i <= 0``: lift-off, approach; the damper never acts at a distance on an
  approaching tool); the contact is re-made when the tool comes back. The force also drops
  to zero, before the tool is out, when a fast rebound makes ``k d_i + c d_i' < 0`` (the
  surface cannot pull). Bilateral rows (e.g.
  the orientation rows of ``FlatFaceOnPlane``) stay rigid.
* :class:`Friction`: regularised Coulomb plus viscous friction at the end-effector frame
  origin (which the package's constraints put on the surface). On each surface row in
  contact, with the sliding velocity ``v_t`` of the end-effector origin relative to the
  surface (tangent to the row), the friction force on the end-effector is::

      f = -(mu F_n v_t / sqrt(|v_t|^2 + v_s^2) + b v_t)          (N)

  ``F_n >= 0`` the row's pressing (normal) force, ``v_s`` the slip velocity below which the
  Coulomb part is regularised (it grows linearly from zero instead of jumping), ``b`` the
  viscous coefficient. The wrench the end-effector exerts ON the surface gains ``-f``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ._validation import as_positive
from .errors import SimulationOptionError

__all__ = ["CompliantContact", "ContactModel", "Friction", "RigidContact"]

_OPT = SimulationOptionError


@dataclass(frozen=True, slots=True)
class RigidContact:
    """The stiff contact: the constraint rows are held exactly (the default plant)."""

    @property
    def compliant(self) -> bool:
        """False: no penetration, no lift-off in the dynamics."""
        return False


@dataclass(frozen=True, slots=True)
class CompliantContact:
    """Kelvin-Voigt normal contact on the surface rows (see the module docstring).

    Args:
        stiffness: ``k``, N/m, > 0 (e.g. 1e5 for a stiff tool on steel, 1e4 for rubber).
        damping: ``c``, N s/m, >= 0 (``2 zeta sqrt(k m_eff)`` gives the damping ratio
            ``zeta`` for an effective mass ``m_eff``).

    Raises:
        SimulationOptionError: a stiffness that is not a finite positive number, a damping
            that is negative or not finite.
    """

    stiffness: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        k = as_positive(
            self.stiffness, "CompliantContact stiffness", unit="N/m",
            what="the contact stiffness", hint="Pass e.g. CompliantContact(stiffness=1e5).",
            error=_OPT,
        )  # fmt: skip
        c = as_positive(
            self.damping, "CompliantContact damping", allow_zero=True, unit="N s/m",
            what="the contact damping",
            hint="Pass e.g. CompliantContact(stiffness=1e5, damping=200.0), or damping=0.0.",
            error=_OPT,
        )  # fmt: skip
        if not (math.isfinite(k) and math.isfinite(c)):
            raise SimulationOptionError(
                f"CompliantContact needs a finite stiffness and damping, got stiffness={k!r} "
                f"N/m, damping={c!r} N s/m. For a stiff contact use RigidContact()."
            )
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "damping", c)

    @property
    def compliant(self) -> bool:
        """True: the surface rows are springs with lift-off."""
        return True


@dataclass(frozen=True, slots=True)
class Friction:
    """Regularised Coulomb plus viscous friction (see the module docstring).

    Args:
        mu: Coulomb coefficient, >= 0 (dimensionless; 0.1-0.3 for lubricated to dry steel).
        viscous: ``b``, N s/m, >= 0.
        slip_velocity: ``v_s``, m/s, > 0: the Coulomb force reaches ``mu F_n / sqrt(2)`` at
            a sliding speed ``v_s``. Smaller is closer to true Coulomb friction but stiffer
            (the friction force changes by ``mu F_n`` over ``~2 v_s``); 1e-3 m/s suits a
            1 kHz loop.

    Raises:
        SimulationOptionError: a negative or non-finite ``mu`` or ``viscous``, a
            ``slip_velocity`` that is not positive.
    """

    mu: float
    viscous: float = 0.0
    slip_velocity: float = 1e-3

    def __post_init__(self) -> None:
        values: dict[str, Any] = {}
        for name, unit, example, allow_zero in (
            ("mu", "", "Friction(mu=0.1)", True),
            ("viscous", "N s/m", "Friction(mu=0.1, viscous=5.0)", True),
            ("slip_velocity", "m/s", "Friction(mu=0.1, slip_velocity=1e-3)", False),
        ):
            x = as_positive(
                getattr(self, name), f"Friction {name}", allow_zero=allow_zero, unit=unit,
                what=f"the friction {name.replace('_', ' ')}", hint=f"Pass e.g. {example}.",
                error=_OPT,
            )  # fmt: skip
            if not math.isfinite(x):
                raise SimulationOptionError(
                    f"Friction {name} must be finite, got {x!r}. Pass e.g. {example}."
                )
            values[name] = x
        for name, x in values.items():
            object.__setattr__(self, name, x)

    @property
    def active(self) -> bool:
        """True unless both coefficients are zero (then friction changes nothing)."""
        return self.mu > 0.0 or self.viscous > 0.0


#: A normal-contact model: :class:`RigidContact` or :class:`CompliantContact`.
ContactModel = RigidContact | CompliantContact
