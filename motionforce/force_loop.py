"""Sampled-time analysis of the force loop along a constraint normal (issue 13).

The controller of eqn 4.24 commands, along each constraint normal ``n``, the force::

    f_k = (1 + K_F) f_D - K_F y_k + K_FI W_k                 (held over [kT, (k+1)T), ZOH)
    y_k = y_{k-1} + alpha (F_k - y_{k-1})                    (LowPassWrenchFilter; alpha = 1: none)
    W_k = W_{k-1} + T (f_D - y_{k-1})                        (the force integral, forward Euler)

with ``F_k`` the contact force measured at the sample instant ``kT``. Along the normal the
arm is a mass ``m_eff = 1 / (n' J_E D^-1 J_E' n)`` (the computed torque cancels the rest of
the dynamics) pressing a Kelvin-Voigt contact of stiffness ``k`` and damping ``c``::

    m_eff x'' = f(t) - (k x + c x'),          F = k x + c x'    (x: penetration, m)

The plant is discretised exactly under the zero-order hold (matrix exponential of the
augmented system), which gives a linear recursion in ``z_k = [x_k, x'_k, y_{k-1}, W_k]``;
its eigenvalues are the closed-loop poles. The loop is stable iff the spectral radius is
< 1.

**Stiff limit.** When ``k T^2 / m_eff -> inf`` at a fixed damping ratio, the contact settles
within a period (``F_{k+1} = f_k``) and, with no filter and no integral, the force error is
multiplied by ``-K_F`` each period: the pole of :func:`motionforce.filters.sampled_force_loop_pole`.
That limit (``K_F < 1``) is what :func:`sampled_force_loop` returns when ``stiffness`` is
None (unknown). A softer contact filters the loop and allows ``K_F >= 1``.

All inputs are SI: s, N/m, N s/m, kg, 1/s.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ._validation import FloatArray, as_real
from .errors import GainError, SampledForceLoopWarning

__all__ = [
    "SampledForceLoop",
    "largest_stable_kf",
    "least_stable_row",
    "sampled_force_loop",
    "warn_unstable",
]

#: The upper end of the search of :func:`largest_stable_kf`.
KF_SEARCH_MAX = 1e4


@dataclass(frozen=True)
class SampledForceLoop:
    """The sampled force loop along one constraint normal (see the module docstring).

    Attributes:
        period: control period ``T``, s.
        kf: force feedback gain ``K_F`` along the normal.
        kfi: force-integral gain ``K_FI``, 1/s (0: no integral).
        alpha: low-pass coefficient of the wrench filter (1: no filter).
        stiffness: contact stiffness ``k``, N/m; None: the stiff limit.
        damping: contact damping ``c``, N s/m.
        effective_mass: ``m_eff`` along the normal, kg (None in the stiff limit).
        poles: closed-loop eigenvalues (complex), in decreasing magnitude.
        spectral_radius: ``max |pole|``.
        stable: ``spectral_radius < 1``.
        max_stable_kf: the largest ``K_F`` with a stable loop, the other parameters kept
            (bisection on the spectral radius; ``inf`` when stable up to
            :data:`KF_SEARCH_MAX`).
    """

    period: float
    kf: float
    kfi: float
    alpha: float
    stiffness: float | None
    damping: float
    effective_mass: float | None
    poles: np.ndarray
    spectral_radius: float
    stable: bool
    max_stable_kf: float

    @property
    def stiffness_number(self) -> float:
        """``k T^2 / m_eff`` (inf in the stiff limit): large means stiff."""
        if self.stiffness is None or self.effective_mass is None:
            return math.inf
        return self.stiffness * self.period**2 / self.effective_mass


def _expm(M: FloatArray) -> FloatArray:
    """Matrix exponential by scaling and squaring with a Taylor series (small matrices)."""
    norm = float(np.max(np.sum(np.abs(M), axis=1)))
    s = max(0, math.ceil(math.log2(norm)) + 1) if norm > 0.5 else 0
    A = M / (2.0**s)
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for i in range(1, 20):
        term = term @ A / i
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def _zoh(stiffness: float, damping: float, mass: float, T: float) -> tuple[FloatArray, FloatArray]:
    """Exact ZOH discretisation of ``m x'' = u - k x - c x'``: ``(Ad (2, 2), Bd (2,))``."""
    A = np.array([[0.0, 1.0], [-stiffness / mass, -damping / mass]])
    aug = np.zeros((3, 3))
    aug[:2, :2] = A * T
    aug[1, 2] = T / mass
    E = _expm(aug)
    return E[:2, :2], E[:2, 2]


def _closed_loop(
    kf: float,
    kfi: float,
    alpha: float,
    T: float,
    zoh: tuple[FloatArray, FloatArray] | None,
    damping: float,
    stiffness: float | None,
) -> FloatArray:
    """The recursion matrix of the module docstring (stiff limit: ``F_{k+1} = f_k``)."""
    beta = 1.0 - alpha
    if zoh is None:
        # state [F_k, y_{k-1}, W_k]; y_k = beta y_{k-1} + alpha F_k, f_k = -kf y_k + kfi W_k,
        # W_{k+1} = W_k - T y_k (f_D drops out of the error recursion)
        return np.array(
            [
                [-kf * alpha, -kf * beta, kfi],
                [alpha, beta, 0.0],
                [-T * alpha, -T * beta, 1.0],
            ]
        )
    Ad, Bd = zoh
    C = np.array([0.0 if stiffness is None else stiffness, damping])
    # state [x_k, v_k, y_{k-1}, W_k]
    M = np.zeros((4, 4))
    # y_k = beta y_{k-1} + alpha C x_k ; u_k = -kf y_k + kfi W_k ; x_{k+1} = Ad x_k + Bd u_k
    M[:2, :2] = Ad - kf * alpha * np.outer(Bd, C)
    M[:2, 2] = -kf * beta * Bd
    M[:2, 3] = kfi * Bd
    M[2, :2] = alpha * C
    M[2, 2] = beta
    # W_{k+1} = W_k + T (f_D - y_k)
    M[3, :2] = -T * alpha * C
    M[3, 2] = -T * beta
    M[3, 3] = 1.0
    return M


def _reduced(M: FloatArray, kfi: float, alpha: float) -> FloatArray:
    """``M`` without the states that do not act: the integral when ``K_FI = 0`` (a pole at
    1 that nothing reads), and the filter state when it is a plain copy (``alpha = 1``:
    nothing reads ``y_{k-1}``, a pole at 0)."""
    n = M.shape[0]
    keep = list(range(n))
    if kfi == 0.0:
        keep.remove(n - 1)
    if alpha == 1.0:
        keep.remove(n - 2)
    return M[np.ix_(keep, keep)]


def _radius(M: FloatArray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(M))))


def _check(
    period: float,
    kf: float,
    kfi: float,
    alpha: float,
    stiffness: float | None,
    damping: float,
    effective_mass: float | None,
) -> tuple[float, float, float, float, float | None, float, float | None]:
    T = as_real(period, "period", error=GainError)
    if not (T > 0 and math.isfinite(T)):
        raise GainError(
            f"period must be a finite time > 0 s, got {period!r}; e.g. 0.001 for a 1 kHz loop."
        )
    kf = as_real(kf, "kf", error=GainError)
    kfi = as_real(kfi, "kfi", error=GainError)
    alpha = as_real(alpha, "alpha", error=GainError)
    for name, x in (("kf", kf), ("kfi", kfi)):
        if not (x >= 0 and math.isfinite(x)):
            raise GainError(f"{name} must be a finite number >= 0, got {x!r}.")
    if not 0.0 < alpha <= 1.0:
        raise GainError(f"alpha must be in (0, 1], got {alpha!r}; 1 means no filter.")
    damping = as_real(damping, "damping", error=GainError)
    if not (damping >= 0 and math.isfinite(damping)):
        raise GainError(
            f"damping must be a finite contact damping >= 0 N s/m, got {damping!r}; e.g. 0 or "
            "2 sqrt(k m_eff) for a critically damped contact."
        )
    if stiffness is not None:
        stiffness = as_real(stiffness, "stiffness", error=GainError)
        if not (stiffness > 0 and math.isfinite(stiffness)):
            raise GainError(
                f"stiffness must be a finite contact stiffness > 0 N/m, got {stiffness!r}; "
                "pass None for the stiff (rigid) limit."
            )
        if effective_mass is None:
            raise GainError(
                "a contact stiffness needs the effective mass along the normal (kg); pass "
                "effective_mass (MotionForceController.check_sampled_stability computes it)."
            )
        effective_mass = as_real(effective_mass, "effective_mass", error=GainError)
        if not (effective_mass > 0 and math.isfinite(effective_mass)):
            raise GainError(
                f"effective_mass must be a finite mass > 0 kg, got {effective_mass!r}; it is "
                "1 / (n' J_E D^-1 J_E' n) along the normal n."
            )
    return T, kf, kfi, alpha, stiffness, damping, effective_mass


def largest_stable_kf(
    period: float,
    *,
    stiffness: float | None = None,
    damping: float = 0.0,
    effective_mass: float | None = None,
    kfi: float = 0.0,
    alpha: float = 1.0,
) -> float:
    """The largest ``K_F`` whose sampled loop is stable (bisection on the spectral radius).

    Returns 0 when the loop is not stable at ``K_F = 0`` (e.g. an undamped contact), and
    ``inf`` when it is stable up to :data:`KF_SEARCH_MAX`. In the stiff limit without filter
    and integral it is 1.

    Raises:
        GainError: an input out of range (see :func:`sampled_force_loop`).
    """
    return sampled_force_loop(
        period,
        0.0,
        stiffness=stiffness,
        damping=damping,
        effective_mass=effective_mass,
        kfi=kfi,
        alpha=alpha,
    ).max_stable_kf


def _bisect(
    kfi: float,
    alpha: float,
    T: float,
    zoh: tuple[FloatArray, FloatArray] | None,
    damping: float,
    stiffness: float | None,
    rtol: float = 1e-6,
) -> float:
    def rho(kf: float) -> float:
        return _radius(
            _reduced(_closed_loop(kf, kfi, alpha, T, zoh, damping, stiffness), kfi, alpha)
        )

    if rho(0.0) >= 1.0:
        return 0.0
    lo, hi = 0.0, 1.0
    while rho(hi) < 1.0:
        lo, hi = hi, 2.0 * hi
        if hi > KF_SEARCH_MAX:
            return math.inf
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if rho(mid) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def sampled_force_loop(
    period: float,
    kf: float,
    *,
    stiffness: float | None = None,
    damping: float = 0.0,
    effective_mass: float | None = None,
    kfi: float = 0.0,
    alpha: float = 1.0,
) -> SampledForceLoop:
    """The closed-loop poles of the sampled force loop along one normal.

    Args:
        period: control period ``T``, s (> 0).
        kf: ``K_F`` (>= 0).
        stiffness: contact stiffness ``k``, N/m (> 0); None: unknown, the stiff limit.
        damping: contact damping ``c``, N s/m (>= 0).
        effective_mass: ``m_eff`` along the normal, kg (> 0); required with ``stiffness``.
        kfi: force-integral gain, 1/s (>= 0).
        alpha: the :class:`~motionforce.filters.LowPassWrenchFilter` coefficient (1: none).

    Returns:
        :class:`SampledForceLoop`.

    Raises:
        GainError: a value out of its range (the message names it).

    Example:
        ``sampled_force_loop(1e-3, 0.5).poles`` holds ``-0.5`` (stiff limit), and
        ``sampled_force_loop(1e-3, 1.5, stiffness=1e5, damping=600.0,
        effective_mass=3.0).stable`` is True.
    """
    T, kf, kfi, alpha, stiffness, damping, mass = _check(
        period, kf, kfi, alpha, stiffness, damping, effective_mass
    )
    zoh = None if stiffness is None else _zoh(stiffness, damping, mass, T)  # type: ignore[arg-type]
    M = _reduced(_closed_loop(kf, kfi, alpha, T, zoh, damping, stiffness), kfi, alpha)
    poles = np.linalg.eigvals(M)
    poles = poles[np.argsort(-np.abs(poles), kind="stable")]
    r = float(np.max(np.abs(poles)))
    return SampledForceLoop(
        period=T,
        kf=kf,
        kfi=kfi,
        alpha=alpha,
        stiffness=stiffness,
        damping=damping,
        effective_mass=mass,
        poles=poles,
        spectral_radius=r,
        stable=r < 1.0,
        max_stable_kf=_bisect(kfi, alpha, T, zoh, damping, stiffness),
    )


def least_stable_row(
    period: float,
    G_w: FloatArray,
    Minv: FloatArray,
    kf: FloatArray,
    kfi: FloatArray,
    surface_rows: npt.NDArray[np.intp],
    *,
    stiffness: float,
    damping: float,
    alpha: float,
) -> SampledForceLoop:
    """The loop of the least stable constraint row (largest spectral radius).

    Args:
        period: control period ``T``, s.
        G_w: constraint gradients (m, k), workspace components; row ``i`` gives the
            normal ``n_i = G_w[i] / |G_w[i]|``.
        Minv: ``J_E D^-1 J_E'`` (k, k): the effective mass along ``n`` is
            ``1 / (n' Minv n)``, kg.
        kf, kfi: ``K_F`` and ``K_FI`` per workspace axis (k,); the row's gains are
            ``n' diag(K) n``.
        surface_rows: the unilateral rows, which get ``stiffness`` and ``damping`` (N/m,
            N s/m); the others the stiff limit.
        alpha: the wrench filter's coefficient (1: none).
    """
    surface = set(np.asarray(surface_rows).tolist())
    worst = sampled_force_loop(period, 0.0)  # replaced by the first row
    worst_radius = -1.0
    for i, g in enumerate(G_w):
        n = g / np.linalg.norm(g)
        kf_n = float(n @ (kf * n))
        kfi_n = float(n @ (kfi * n))
        if i in surface:
            rec = sampled_force_loop(
                period,
                kf_n,
                stiffness=stiffness,
                damping=damping,
                effective_mass=1.0 / float(n @ Minv @ n),
                kfi=kfi_n,
                alpha=alpha,
            )
        else:
            rec = sampled_force_loop(period, kf_n, kfi=kfi_n, alpha=alpha)
        if rec.spectral_radius > worst_radius:
            worst, worst_radius = rec, rec.spectral_radius
    return worst


def warn_unstable(rec: SampledForceLoop, period: float, alpha: float, stacklevel: int = 2) -> None:
    """Warn (:class:`~motionforce.errors.SampledForceLoopWarning`) that the loop ``rec`` at
    ``period`` (s) with the filter ``alpha`` is predicted unstable, with the fix."""
    where = (
        "a rigid contact (stiff limit)"
        if rec.stiffness is None
        else f"a contact of stiffness {rec.stiffness:.3g} N/m, damping "
        f"{rec.damping:.3g} N s/m, effective mass {rec.effective_mass:.3g} kg"
    )
    warnings.warn(
        f"sampled force loop (period {period} s) with K_F = {rec.kf:.3g}, K_FI = "
        f"{rec.kfi:.3g} 1/s and filter alpha = {alpha} on {where}: spectral radius "
        f"{rec.spectral_radius:.4g} >= 1, the force error "
        f"{'does not decay' if rec.spectral_radius == 1.0 else 'diverges'}. The "
        f"largest stable K_F there is {rec.max_stable_kf:.3g}; lower K_F, or use a "
        f"LowPassWrenchFilter (LowPassWrenchFilter.deadbeat(K_F) on a rigid contact).",
        SampledForceLoopWarning,
        stacklevel=stacklevel + 1,
    )
