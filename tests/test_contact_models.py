"""Tests of :mod:`motionforce.contact_models`: the records keep good values, reject bad ones."""

from __future__ import annotations

import math

import pytest

from motionforce.contact_models import CompliantContact, Friction, RigidContact
from motionforce.errors import SimulationOptionError


def test_good_values_are_kept_as_floats() -> None:
    c = CompliantContact(10**5, 200)
    assert (c.stiffness, c.damping) == (1e5, 200.0) and isinstance(c.stiffness, float)
    assert c.compliant and not RigidContact().compliant
    f = Friction(0.3, viscous=2, slip_velocity=1e-4)
    assert (f.mu, f.viscous, f.slip_velocity) == (0.3, 2.0, 1e-4) and f.active
    assert not Friction(0.0).active


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: CompliantContact(0.0), r"stiffness must be > 0 N/m"),
        (lambda: CompliantContact(-1e5), r"stiffness must be > 0 N/m"),
        (lambda: CompliantContact(math.inf), "finite"),
        (lambda: CompliantContact("stiff"), "stiffness"),  # type: ignore[arg-type]
        (lambda: CompliantContact(1e5, -1.0), r"damping must be >= 0 N s/m"),
        (lambda: Friction(-0.1), r"mu must be >= 0"),
        (lambda: Friction(math.nan), "mu"),
        (lambda: Friction(0.1, viscous=-2.0), "viscous must be >= 0"),
        (lambda: Friction(0.1, slip_velocity=0.0), r"slip_velocity must be > 0 m/s"),
        (lambda: Friction(True), "mu"),  # type: ignore[arg-type]
    ],
)
def test_bad_values_name_the_value_the_range_and_a_fix(build: object, match: str) -> None:
    with pytest.raises(SimulationOptionError, match=match) as info:
        build()  # type: ignore[operator]
    assert "e.g." in str(info.value)


def test_records_are_frozen() -> None:
    f = Friction(0.1)
    with pytest.raises(AttributeError):
        f.mu = 0.2  # type: ignore[misc]
