"""Metrics: column shapes, and the named metrics wired to motionforce.analysis."""

import math

import numpy as np
import pytest

from motionforce.errors import StudyError
from motionforce.sweep import Metric, get_builder, metric_by_name, metric_names

SHORT = {"t_final": 0.6, "dt": 5e-3}


@pytest.fixture(scope="module")
def runs():
    b = get_builder("planar_circle")
    out = {}
    for kf in (0.0, 2.0):
        trial = b({**SHORT, "kf": kf, "model_m2_scale": 1.2}, 0)
        out[kf] = (trial.simulate(), trial)
    exact = b(SHORT, 0)
    out["exact"] = (exact.simulate(), exact)
    return out


def test_a_metric_fills_its_columns_from_a_number_a_sequence_or_a_mapping(runs):
    log, trial = runs["exact"]
    assert Metric("one", lambda lg, tr: 3).measure(log, trial) == {"one": 3.0}
    two = Metric("two", lambda lg, tr: (1, 2), ("a", "b")).measure(log, trial)
    assert two == {"a": 1.0, "b": 2.0}
    mapped = Metric("m", lambda lg, tr: {"b": 2, "a": 1}, ("a", "b")).measure(log, trial)
    assert mapped == {"a": 1.0, "b": 2.0}


def test_a_metric_returning_the_wrong_number_of_values_is_an_error(runs):
    log, trial = runs["exact"]
    with pytest.raises(StudyError, match="2 values"):
        Metric("bad", lambda lg, tr: (1, 2)).measure(log, trial)


def test_force_error_metric_follows_the_one_over_one_plus_kf_law(runs):
    m = metric_by_name("force_error", t_from=0.3)
    f0 = m.measure(*runs[0.0])
    f2 = m.measure(*runs[2.0])
    assert f0["force_error_max"] > 0.1
    assert f2["force_error_max"] == pytest.approx(f0["force_error_max"] / 3.0, rel=1e-6)
    assert f2["force_error_rms"] == pytest.approx(f0["force_error_rms"] / 3.0, rel=1e-6)


def test_exact_model_has_no_lti_deviation_nor_force_error(runs):
    log, trial = runs["exact"]
    assert metric_by_name("lti_deviation").measure(log, trial)["lti_deviation"] < 1e-8
    assert metric_by_name("force_error").measure(log, trial)["force_error_max"] < 1e-9


def test_settling_time_is_later_for_a_tighter_band(runs):
    log, trial = runs["exact"]
    loose = metric_by_name("settling_time", tolerance=5e-2).measure(log, trial)["settling_time"]
    tight = metric_by_name("settling_time", tolerance=1e-6).measure(log, trial)["settling_time"]
    # |e| starts at 0.1 rad and decays with a triple pole at -5: 5e-2 is crossed early on,
    # 1e-6 not within 0.6 s
    assert 0.0 < loose < 0.6 and math.isinf(tight)


def test_every_named_metric_measures_a_run(runs):
    log, trial = runs[2.0]
    for name in metric_names():
        values = metric_by_name(name).measure(log, trial)
        assert values and all(np.isfinite(v) or math.isinf(v) for v in values.values())


def test_unknown_metric_and_bad_options_are_named():
    with pytest.raises(StudyError, match="'force_err'"):
        metric_by_name("force_err")
    with pytest.raises(StudyError, match="t_from"):
        metric_by_name("force_error", t_from=-1.0)
