"""Tests of :mod:`motionforce.plants.pinocchio` against closed forms and physical laws.

The "block" is a point mass on two prismatic joints (x, then y; a slider of mass ``M1``
carries the body of mass ``M2``), so the mass matrix is ``diag(M1 + M2, M2)`` and every
motion has a closed form:

* Coulomb friction on a rigid plane: constant deceleration ``mu M2 g / (M1 + M2)`` and the
  work-energy theorem ``dKE = mu F_n dx``; viscous friction: ``v0 exp(-b t / M_x)``; a
  push that balances friction keeps the speed: ``F = mu F_n + b v``.
* A plane sliding under the block (``Moving``) drags it by viscous friction: the first-order
  ODE ``M_x v' = -b (v - v_s(t))`` solved in closed form.
* Compliant contact: static penetration ``F / k``; a planar arm's bounce on the spring lasts
  half a period ``pi sqrt(m_eff / k)`` with ``m_eff = 1 / (n' J D^-1 J' n)`` computed here
  with Pinocchio, and leaves with the incoming speed (no damping).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pinocchio as pin
import pytest
from _block import M2, MX, G, block

from motionforce import Robot, planar_arm_urdf
from motionforce.constraints import Moving, Oscillation, Plane
from motionforce.contact_models import CompliantContact, Friction, RigidContact
from motionforce.errors import (
    ContactLostError,
    ContactWarning,
    ShapeError,
    SimulationOptionError,
)
from motionforce.plants.base import Plant
from motionforce.plants.pinocchio import PinocchioPlant

FLOOR = Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def test_plant_implements_the_protocol() -> None:
    plant = PinocchioPlant(block(), FLOOR)
    assert isinstance(plant, Plant)
    plant.reset([0.1, 0.0], [0.0, 0.0], t=0.5)
    q, _v = plant.state()
    q[0] = 9.0  # a copy
    assert plant.state()[0][0] == 0.1 and plant.time == 0.5


def test_coulomb_deceleration_and_work_energy() -> None:
    mu, v0, T = 0.3, 1.0, 0.2
    plant = PinocchioPlant(block(), FLOOR, friction=Friction(mu, slip_velocity=1e-5), step=1e-3)
    plant.reset([0.0, 0.0], [v0, 0.0])
    fn = M2 * G
    summary = plant.summary()
    assert summary.normal_force == pytest.approx(fn, rel=1e-12)
    # the surface is dragged along the motion (+x) by mu F_n, pressed down by F_n
    np.testing.assert_allclose(plant.contact_wrench(), [mu * fn, -fn], rtol=1e-8)
    plant.advance(np.zeros(2), T)
    q, v = plant.state()
    a = mu * fn / MX
    assert v[0] == pytest.approx(v0 - a * T, rel=1e-8)
    assert q[0] == pytest.approx(v0 * T - 0.5 * a * T**2, rel=1e-8)
    # work-energy: the kinetic energy lost is the friction's work mu F_n dx
    assert 0.5 * MX * (v0**2 - v[0] ** 2) == pytest.approx(mu * fn * q[0], rel=1e-8)
    assert abs(q[1]) < 1e-12 and abs(v[1]) < 1e-10


def test_viscous_decay() -> None:
    b, v0, T = 3.0, 0.4, 0.3
    plant = PinocchioPlant(block(), FLOOR, friction=Friction(0.0, viscous=b), step=1e-3)
    plant.reset([0.0, 0.0], [v0, 0.0])
    plant.advance(np.zeros(2), T)
    assert plant.state()[1][0] == pytest.approx(v0 * math.exp(-b * T / MX), rel=1e-10)


def test_push_balancing_friction_keeps_the_speed() -> None:
    mu, b, vs, v0, press = 0.2, 1.5, 1e-3, 0.2, 5.0
    fn = M2 * G + press
    push = mu * fn * v0 / math.sqrt(v0**2 + vs**2) + b * v0
    plant = PinocchioPlant(block(), FLOOR, friction=Friction(mu, b, vs), step=1e-3)
    plant.reset([0.0, 0.0], [v0, 0.0])
    tau = np.array([push, -press])
    plant.advance(tau, 0.2)
    assert plant.state()[1][0] == pytest.approx(v0, rel=1e-10)
    np.testing.assert_allclose(plant.contact_wrench(), [push, -fn], rtol=1e-10)
    np.testing.assert_allclose(plant.summary().friction, [push, 0.0], rtol=1e-10)


def test_moving_plane_drags_the_block() -> None:
    amp, w, b, T = 0.05, 4.0, 5.0, 0.5
    floor = Moving(Plane((0.0, 0.0, 0.0), (0.0, 1.0, 0.0)), Oscillation((1.0, 0.0, 0.0), amp, w))
    plant = PinocchioPlant(block(), floor, friction=Friction(0.0, viscous=b), step=1e-3)
    plant.reset([0.0, 0.0], [0.0, 0.0])
    plant.advance(np.zeros(2), T)
    tau_c = MX / b

    def v_ss(t: float) -> float:
        return amp * w * (math.cos(w * t) + w * tau_c * math.sin(w * t)) / (1 + (w * tau_c) ** 2)

    expected = v_ss(T) - v_ss(0.0) * math.exp(-T / tau_c)
    assert plant.state()[1][0] == pytest.approx(expected, rel=1e-8)


def test_compliant_static_penetration_is_force_over_stiffness() -> None:
    k, press = 1e4, 5.0
    contact = CompliantContact(k, damping=2.0 * math.sqrt(k * M2))  # critically damped
    plant = PinocchioPlant(block(), FLOOR, contact=contact, step=1e-3)
    plant.reset([0.0, 0.0], [0.0, 0.0])
    plant.advance([0.0, -press], 0.4)
    r = plant.summary()
    fn = M2 * G + press
    assert r.in_contact and plant.in_contact()
    assert r.penetration == pytest.approx(fn / k, rel=1e-8)
    assert r.normal_force == pytest.approx(fn, rel=1e-8)
    np.testing.assert_allclose(plant.contact_wrench(), [0.0, -fn], rtol=1e-8, atol=1e-9)


def _arm_over_plane(gap: float, speed: float) -> tuple[Robot, Plane, np.ndarray, np.ndarray]:
    arm = Robot.from_urdf(planar_arm_urdf(2), "ee", workspace="xy", gravity=(0.0, 0.0, 0.0))
    q0 = np.array([0.3, 1.2])
    st = arm.state_at(q0)
    n = np.array([0.0, 1.0, 0.0])
    plane = Plane(st.position - gap * n, n)
    v0 = np.linalg.solve(st.J6[:2], -speed * n[:2])  # the tool moves straight down
    return arm, plane, q0, v0


def _m_eff(arm: Robot, q: np.ndarray, n: np.ndarray) -> float:
    model = arm.model
    data = model.createData()
    D = pin.crba(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId("ee"), pin.LOCAL_WORLD_ALIGNED)
    Jn = n @ J[:3]
    return 1.0 / float(Jn @ np.linalg.solve(D, Jn))


def test_bounce_lasts_half_a_spring_period_and_keeps_the_speed() -> None:
    k, speed, gap, h = 1e5, 0.05, 5e-4, 1e-4
    arm, plane, q0, v0 = _arm_over_plane(gap, speed)
    plant = PinocchioPlant(arm, plane, contact=CompliantContact(k), step=h, contact_check="ignore")
    plant.reset(q0, v0)
    times, depth = [], []
    q_touch = None
    for _ in range(int(0.03 / h)):
        plant.advance([0.0, 0.0], h)
        r = plant.summary()
        times.append(plant.time)
        depth.append(r.penetration)
        if q_touch is None and r.penetration > 0:
            q_touch = plant.state()[0]
    d = np.array(depth)
    t = np.array(times)
    crossings = []
    for i in np.flatnonzero(np.diff(np.sign(d)) != 0):
        crossings.append(t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i]))
    assert len(crossings) == 2 and plant.lift_offs == 1 and not plant.in_contact()
    assert q_touch is not None
    predicted = math.pi * math.sqrt(_m_eff(arm, q_touch, np.array([0.0, 1.0, 0.0])) / k)
    assert crossings[1] - crossings[0] == pytest.approx(predicted, rel=2e-3)
    # no damping: the tool leaves with the speed it came with
    q, v = plant.state()
    up = float(arm.state_at(q, v).twist6[1])
    assert up == pytest.approx(speed, rel=2e-3)


def _kelvin_voigt_release(k: float, c: float, m: float, v0: float) -> tuple[float, float]:
    """Closed form of a mass ``m`` hitting ``F = max(0, k d + c d')`` at ``v0`` (no other
    force): ``d = v0 / wd e^(-z wn t) sin(wd t)`` until ``k d + c d' = 0`` (bisection on its
    first root); returns ``(contact time, exit speed)``."""
    wn = math.sqrt(k / m)
    z = c / (2.0 * math.sqrt(k * m))
    wd = wn * math.sqrt(1.0 - z * z)

    def d(t: float) -> float:
        return v0 / wd * math.exp(-z * wn * t) * math.sin(wd * t)

    def dd(t: float) -> float:
        return v0 * math.exp(-z * wn * t) * (math.cos(wd * t) - z * wn / wd * math.sin(wd * t))

    lo, hi = 1e-9, math.pi / wd  # F(0+) = c v0 > 0 and F(pi / wd) = c d' < 0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if k * d(mid) + c * dd(mid) > 0 else (lo, mid)
    return lo, -dd(lo)


def test_damped_impact_matches_the_kelvin_voigt_closed_form() -> None:
    # the block falls on a damped spring, gravity cancelled by the y force: free flight at
    # v0 to the surface (no force at a distance: c v0 / k = 0.8 mm > the 0.2 mm gap), then
    # the linear spring-damper until its force k d + c d' reaches zero, then free flight up
    k, zeta, v0, gap, h = 1e5, 0.3, 0.3, 2e-4, 4e-5
    c = 2.0 * zeta * math.sqrt(k * M2)
    plant = PinocchioPlant(
        block(), FLOOR, contact=CompliantContact(k, c), step=h, contact_check="ignore"
    )
    plant.reset([0.0, gap], [0.0, -v0])
    hold = [0.0, M2 * G]
    t_touch = gap / v0
    n_before = int(t_touch / h) - 1
    plant.advance(hold, n_before * h)  # just before touching: untouched, full speed
    q, v = plant.state()
    assert v[1] == pytest.approx(-v0, rel=1e-12) and plant.summary().normal_force == 0.0
    assert q[1] == pytest.approx(gap - v0 * n_before * h, rel=1e-12)
    t_contact, v_exit = _kelvin_voigt_release(k, c, M2, v0)
    times, pressing = [], []
    while plant.time < t_touch + t_contact + 2e-3:
        plant.advance(hold, h)
        times.append(plant.time)
        pressing.append(plant.summary().normal_force > 0.0)
    on = np.array(times)[np.array(pressing)]
    assert on[-1] - on[0] == pytest.approx(t_contact, abs=3 * h)
    assert on[0] == pytest.approx(t_touch, abs=2 * h)
    assert plant.state()[1][1] == pytest.approx(v_exit, rel=2e-3)  # restitution of the law
    assert 0.05 < v_exit / v0 < 0.9  # damped, not vacuous


def test_lift_off_raises_by_default_and_warns_on_request() -> None:
    k = 1e4
    contact = CompliantContact(k, damping=2.0 * math.sqrt(k * M2))
    for check in ("raise", "warn"):
        plant = PinocchioPlant(block(), FLOOR, contact=contact, step=1e-3, contact_check=check)
        plant.reset([0.0, -M2 * G / k], [0.0, 0.0])  # resting on the spring
        assert plant.in_contact()
        pull = [0.0, 2.0 * M2 * G]  # pulled up by twice its weight
        if check == "raise":
            with pytest.raises(ContactLostError, match="lifted off"):
                plant.advance(pull, 0.1)
        else:
            with pytest.warns(ContactWarning, match="lifted off"):
                plant.advance(pull, 0.1)
            r = plant.summary()
            assert plant.lift_offs == 1 and not r.in_contact and r.penetration < 0


def test_rigid_pull_is_reported() -> None:
    plant = PinocchioPlant(block(), FLOOR)
    plant.reset([0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ContactLostError, match="pull"):
        plant.advance([0.0, 3.0 * M2 * G], 1e-3)


def test_removed_surface_lets_the_block_fall() -> None:
    press, T = 5.0, 0.1
    plant = PinocchioPlant(block(), FLOOR, friction=Friction(0.5))
    plant.reset([0.0, 0.0], [0.0, 0.0])
    plant.advance([0.0, -press], 1e-3)
    assert plant.in_contact()
    plant.remove_surface()
    assert not plant.in_contact()
    np.testing.assert_array_equal(plant.contact_wrench(), np.zeros(2))
    q1 = plant.state()[0][1]
    plant.advance([0.0, -press], T)
    assert plant.state()[0][1] - q1 == pytest.approx(-0.5 * (G + press / M2) * T**2, rel=1e-10)


def test_effort_limits_clip_the_torque() -> None:
    plant = PinocchioPlant(block(effort=10.0), None, step=1e-3)
    plant.reset([0.0, 0.0], [0.0, 0.0])
    plant.advance([50.0, M2 * G], 0.1)  # x clipped to 10 N; y holds the weight
    assert plant.state()[1][0] == pytest.approx(10.0 / MX * 0.1, rel=1e-10)
    free = PinocchioPlant(block(effort=10.0), None, torque_limits="ignore")
    free.reset([0.0, 0.0], [0.0, 0.0])
    free.advance([50.0, M2 * G], 0.1)
    assert free.state()[1][0] == pytest.approx(50.0 / MX * 0.1, rel=1e-10)


def test_step_beyond_rk4_stability_is_rejected() -> None:
    plant = PinocchioPlant(block(), FLOOR, contact=CompliantContact(1e9), step=1e-3)
    plant.reset([0.0, 0.0], [0.0, 0.0])
    with pytest.raises(SimulationOptionError, match=r"largest stable step is .* step <="):
        plant.advance([0.0, 0.0], 1e-3)
    # the largest stable step of an undamped spring: 2 sqrt(2) / omega
    limit = 2.0 * math.sqrt(2.0) / math.sqrt(1e9 / M2)
    ok = PinocchioPlant(block(), FLOOR, contact=CompliantContact(1e9), step=0.99 * limit)
    ok.reset([0.0, 0.0], [0.0, 0.0])
    ok.advance([0.0, 0.0], 0.99 * limit)
    bad = PinocchioPlant(block(), FLOOR, contact=CompliantContact(1e9), step=1.01 * limit)
    bad.reset([0.0, 0.0], [0.0, 0.0])
    with pytest.raises(SimulationOptionError):
        bad.advance([0.0, 0.0], 1.01 * limit)


def test_approach_from_above_touches_without_a_report() -> None:
    k = 1e4
    contact = CompliantContact(k, damping=2.0 * math.sqrt(k * M2))
    plant = PinocchioPlant(block(), FLOOR, contact=contact, step=1e-3)  # contact_check="raise"
    plant.reset([0.0, 0.05], [0.0, 0.0])  # 5 cm above the table
    assert not plant.in_contact() and plant.summary().penetration == pytest.approx(-0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plant.advance([0.0, 0.0], 0.4)  # falls, lands (no lift-off: critically damped)
    assert plant.in_contact() and plant.lift_offs == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"step": 0.0}, "step"),
        ({"torque_limits": "soft"}, "torque_limits"),
        ({"contact_check": "maybe"}, "contact_check"),
        ({"contact": "soft"}, "contact must be"),
        ({"friction": 0.3}, "friction must be"),
        ({"baumgarte": -1.0}, "baumgarte"),
    ],
)
def test_bad_options_are_rejected(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(SimulationOptionError, match=match):
        PinocchioPlant(block(), FLOOR, **kwargs)  # type: ignore[arg-type]


def test_bad_state_and_torque_are_rejected() -> None:
    plant = PinocchioPlant(block(), FLOOR, contact=RigidContact())
    with pytest.raises(ShapeError):
        plant.reset([0.0], [0.0, 0.0])
    plant.reset([0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ShapeError):
        plant.advance([1.0, 2.0, 3.0], 1e-3)
    with pytest.raises(SimulationOptionError, match="duration"):
        plant.advance([0.0, 0.0], -1.0)
    assert plant.time == 0.0
