"""motionforce.control_output: the saturation rule of ControlOutput.torque, checked against
its definition (the largest motion scale s in [0, 1] that fits the limits)."""

from __future__ import annotations

import numpy as np
import pytest

from motionforce import ControlOutput


def _out(rng: np.random.Generator, n: int, limits: np.ndarray | None) -> ControlOutput:
    z = np.zeros(n)
    motion = rng.uniform(-200, 200, n)
    return ControlOutput(
        t=0.0,
        tau_free=rng.uniform(-50, 50, n) + motion,  # the kept part plus the motion part
        wrench_gain=rng.uniform(-1, 1, (n, 6)),
        e=z, e_dot=z, integral=z, integral_rate=z, u=z, qdd_command=z,
        wrench_desired=np.zeros(6), wrench_desired_raw=np.zeros(6), manifold=None,
        tau_motion=motion, limits=limits,
    )  # fmt: skip


def test_without_limits_the_torque_is_affine_in_the_wrench() -> None:
    rng = np.random.default_rng(0)
    out = _out(rng, 6, None)
    w = rng.uniform(-10, 10, 6)
    np.testing.assert_allclose(out.torque(w), out.tau_free + out.wrench_gain @ w, rtol=0, atol=0)
    assert not out.saturated


@pytest.mark.parametrize("seed", range(20))
def test_the_motion_part_is_scaled_by_the_largest_s_that_fits(seed: int) -> None:
    rng = np.random.default_rng(seed)
    out = _out(rng, 6, np.full(6, 120.0))
    w = rng.uniform(-10, 10, 6)
    full = out.tau_free + out.wrench_gain @ w
    kept = full - out.tau_motion  # type: ignore[operator]
    if np.any(np.abs(kept) > 120.0):
        pytest.skip("this draw does not fit at s = 0 (the clipped case is tested below)")
    tau = out.torque(w)
    s = out.saturation
    np.testing.assert_allclose(tau, kept + s * out.tau_motion, rtol=0, atol=1e-12)
    assert np.all(np.abs(tau) <= 120.0 + 1e-9)
    fits = lambda x: bool(np.all(np.abs(kept + x * out.tau_motion) <= 120.0))  # noqa: E731
    if s < 1.0:
        assert out.saturated and not out.clipped
        assert not fits(min(1.0, s + 1e-9))  # s is the largest
    else:
        assert fits(1.0) and not out.saturated


def test_when_even_s_zero_does_not_fit_the_torque_is_clipped_and_flagged() -> None:
    rng = np.random.default_rng(5)
    out = _out(rng, 3, np.array([10.0, 500.0, 500.0]))
    out.tau_free[:] = [40.0, 100.0, -100.0]  # kept [40, 0, 0]: joint 0 does not fit
    out.wrench_gain[:] = 0.0
    out.tau_motion[:] = [0.0, 100.0, -100.0]  # type: ignore[index]
    tau = out.torque(np.zeros(6))
    assert out.saturated and out.clipped
    np.testing.assert_allclose(tau, [10.0, 100.0, -100.0], rtol=0, atol=1e-12)
