"""Result tables (Parquet and CSV, exact floats) and the on-disk run cache."""

import json
import math

import pytest

from motionforce.errors import SweepError
from motionforce.sweep import ResultTable, RunCache

COLS = ("run", "seed", "kf", "mode", "force_error_max", "status", "error", "wall_time_s")


def _table():
    rows = (
        {
            "run": 0,
            "seed": 11,
            "kf": 0.1,
            "mode": "sampled",
            "force_error_max": 1 / 3,
            "status": "ok",
            "error": "",
            "wall_time_s": 0.25,
        },
        {
            "run": 1,
            "seed": 12,
            "kf": 2.0,
            "mode": "continuous",
            "force_error_max": math.nan,
            "status": "failed",
            "error": "ContactLostError: contact lost",
            "wall_time_s": 0.5,
        },
    )
    return ResultTable(COLS, rows)


def _same(a, b):
    return all(
        (x == y) or (isinstance(x, float) and math.isnan(x) and math.isnan(y))
        for ra, rb in zip(a.without(()), b.without(()), strict=True)
        for x, y in zip(ra, rb, strict=True)
    )


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_saved_table_reads_back_bit_for_bit(tmp_path, suffix):
    t = _table()
    back = ResultTable.load(t.save(tmp_path / f"results{suffix}"))
    assert back.columns == COLS and _same(t, back)
    assert back.rows[0]["force_error_max"].hex() == (1 / 3).hex()


def test_unknown_table_format_is_an_error(tmp_path):
    with pytest.raises(SweepError, match=r"\.parquet or \.csv"):
        _table().save(tmp_path / "results.xlsx")


def test_ok_keeps_only_successful_runs():
    assert [r["run"] for r in _table().ok()] == [0]


def test_cache_returns_what_was_put_and_nothing_else(tmp_path):
    cache = RunCache(tmp_path / "c")
    row = {"key": "ab" * 32, "x": 0.1 + 0.2, "nan": math.nan}
    assert cache.get(row["key"]) is None
    cache.put(row["key"], row)
    got = cache.get(row["key"])
    assert got["x"] == 0.1 + 0.2 and math.isnan(got["nan"])
    assert cache.keys() == {row["key"]}
    assert not list((tmp_path / "c").rglob("*.tmp"))  # written atomically, no leftovers


def test_unreadable_or_foreign_cache_records_count_as_missing(tmp_path):
    cache = RunCache(tmp_path)
    key = "cd" * 32
    path = tmp_path / key[:2] / f"{key}.json"
    path.parent.mkdir()
    path.write_text('{"key": "cdcd')  # a torn write of another tool
    assert cache.get(key) is None
    path.write_text(json.dumps({"key": "other"}))
    assert cache.get(key) is None
