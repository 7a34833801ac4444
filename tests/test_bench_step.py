"""``benchmarks/bench_step.py``'s inline laws are the package's law.

The bound table times :class:`InlineSphereLaw`, the Panda-on-a-sphere law of
``MotionForceController.compute`` written out as the fewest numpy calls, and
:class:`ScalarSphereLaw`, the same with its small vectors in Python floats (also with the
package's state contract); their figures mean something only if they compute the same
torque. Here it is held to ``compute()`` (the lean
Python law) over 300 seeded 1 ms steps, with the default ``MeasuredFriction()`` (its filter
state carried from step to step) and with ``friction=None``.
"""

from __future__ import annotations

from typing import Any

import pytest
from _bench import load_benchmark

import motionforce as mf


@pytest.fixture(scope="module")
def bench() -> Any:
    return load_benchmark("bench_step")


@pytest.fixture(scope="module")
def panda(bench: Any) -> mf.Robot:
    return mf.Robot.from_example("panda", "panda_hand", locked_joints=bench.PANDA_LOCK)


@pytest.mark.parametrize(
    ("scalar", "contract"),
    [(False, False), (True, False), (True, True)],
    ids=["numpy", "scalar", "scalar+contract"],
)
@pytest.mark.parametrize("friction", [True, False], ids=["measured", "none"])
def test_inline_law_reproduces_compute(
    bench: Any, panda: mf.Robot, friction: bool, scalar: bool, contract: bool
) -> None:
    case, law = bench.inline_pair(panda, friction, scalar, contract)
    # same law, different order of the same products: round-off, a few ulps of |tau|
    assert bench.check_inline_law(case, law, 300, seed=11) < 1e-13


def test_the_contract_law_keeps_the_state_read_only_and_its_record(
    bench: Any, panda: mf.Robot
) -> None:
    # the "+contract" column pays for what RobotState and the manifold keep: check it does
    case, law = bench.inline_pair(panda, True, scalar=True, contract=True)
    law.reset()
    law(1e-3, case.q, case.v, case.wrench)
    row = law.row
    assert not row.J_E.flags.writeable  # the state's arrays are read-only
    ms = case.controller.manifold
    case.controller.reset()
    case.controller.compute(1e-3, case.q, case.v, case.wrench)
    ref = case.controller.last_output.manifold
    assert row.partition == ref.partition == ms.partition
    assert row.h == pytest.approx(float(ref.h[0]), abs=1e-15)
    assert row.gamma == pytest.approx(float(ref.gamma[0]), rel=1e-12)
    assert row.conditioning == pytest.approx(ref.conditioning, rel=1e-12)


def test_the_parts_table_prints_every_part(
    bench: Any, panda: mf.Robot, capsys: pytest.CaptureFixture[str]
) -> None:
    bench.parts_table(panda, 1, 3)
    lines = capsys.readouterr().out.splitlines()
    labels = [ln[:34].strip() for ln in lines[2:]]
    assert labels == [
        "floor", "compute(), compiled=False", "RobotState.update", "Sphere.row_terms",
        "ConstraintManifold.evaluate_row", "ConstraintManifold.evaluate",
    ]  # fmt: skip
    assert all(float(ln.split()[-1]) > 0.0 for ln in lines[3:])
