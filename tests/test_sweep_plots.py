"""Heat maps and robustness curves show the aggregated values of the table."""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pytest

from motionforce.errors import StudyError
from motionforce.sweep import ResultTable, aggregate, heatmap, robustness_curve

COLS = ("run", "kf", "m", "f", "status")


def _table():
    rows, i = [], 0
    for kf in (0.0, 1.0, 2.0):
        for m in (0.9, 1.1):
            for rep in (0, 1):  # two replicates: f = (m - 1) / (1 + kf) +- 0.01
                rows.append(
                    {
                        "run": i,
                        "kf": kf,
                        "m": m,
                        "f": (m - 1) / (1 + kf) + 0.01 * (2 * rep - 1),
                        "status": "ok",
                    }
                )
                i += 1
    rows.append({"run": i, "kf": 2.0, "m": 1.1, "f": math.nan, "status": "failed"})
    return ResultTable(COLS, tuple(rows))


def test_aggregate_means_over_replicates_and_skips_failed_runs():
    agg = aggregate(_table(), ("kf", "m"), "f")
    assert len(agg) == 6
    for (kf, m), v in agg.items():
        assert v == pytest.approx((m - 1) / (1 + kf), abs=1e-15)


def test_heatmap_cells_are_the_mean_of_each_parameter_pair():
    fig = heatmap(_table(), "kf", "m", "f")
    cells = np.asarray(fig.axes[0].images[0].get_array())
    assert cells.shape == (2, 3)  # rows: m = 0.9, 1.1; columns: kf = 0, 1, 2
    expected = [[(m - 1) / (1 + kf) for kf in (0.0, 1.0, 2.0)] for m in (0.9, 1.1)]
    np.testing.assert_allclose(cells, expected, atol=1e-15)
    plt.close(fig)


def test_robustness_curve_has_one_line_per_group_through_the_means_and_a_band():
    fig = robustness_curve(_table(), "kf", "f", group="m")
    ax = fig.axes[0]
    assert len(ax.lines) == 2 and len(ax.collections) == 2
    for line, m in zip(ax.lines, (0.9, 1.1), strict=True):
        np.testing.assert_allclose(line.get_xdata(), [0.0, 1.0, 2.0])
        np.testing.assert_allclose(
            line.get_ydata(), [(m - 1) / (1 + k) for k in (0, 1, 2)], atol=1e-15
        )
    plt.close(fig)


def test_unknown_column_is_named():
    with pytest.raises(StudyError, match="'g'"):
        heatmap(_table(), "kf", "m", "g")
