"""Studies: the TOML format, checks before any run, and run keys."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from motionforce.errors import StudyError
from motionforce.sweep import ParameterSpace, Study, load_study, run_key

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "studies" / "planar_kf_mass.toml"

VALID = """
[study]
name = "s"
builder = "planar_circle"
metrics = ["force_error"]
t_from = 0.1

[fixed]
t_final = 0.2

[grid]
kf = [0.0, 1.0]

[sample]
method = "random"
n = 3
[sample.ranges]
model_m2_scale = [0.9, 1.1]

[[plot]]
kind = "heatmap"
x = "kf"
y = "model_m2_scale"
metric = "force_error_max"
"""


def _write(tmp_path, text):
    p = tmp_path / "study.toml"
    p.write_text(textwrap.dedent(text))
    return p


def test_example_study_loads_with_its_runs_and_plots():
    study = load_study(EXAMPLE)
    assert len(study) == 5 * 5 * 2 and len(study.tasks()) == 50
    assert len(load_study(EXAMPLE.with_name("sampled_kf.toml"))) == 7
    assert study.builder.name == "planar_circle"
    assert [p.kind for p in study.plots] == ["heatmap", "curve"]
    assert study.columns[:4] == ("run", "seed", "kf", "model_m2_scale")


def test_valid_file_gives_the_space_it_describes(tmp_path):
    study = load_study(_write(tmp_path, VALID))
    assert len(study) == 6
    assert {t.point.params["kf"] for t in study.tasks()} == {0.0, 1.0}
    assert all(0.9 <= t.point.params["model_m2_scale"] <= 1.1 for t in study.tasks())
    assert all(t.resolved["t_final"] == 0.2 for t in study.tasks())


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('name = "s"', "name = 3", "[study] name"),
        ('builder = "planar_circle"', 'builder = "planar"', "[study] builder"),
        ('metrics = ["force_error"]', 'metrics = ["force_error", "speed"]', "[study] metrics[1]"),
        ("t_from = 0.1", "t_from = -1", "[study] t_from"),
        ("t_from = 0.1", "t_frm = 1", "[study] t_frm"),
        ("kf = [0.0, 1.0]", "kf = 0.5", "[grid] kf"),
        ("kf = [0.0, 1.0]", 'kf = [0.0, "big"]', "[grid] kf[1]"),
        ("kf = [0.0, 1.0]", "friction = [0.1]", "[grid] friction"),
        ("t_final = 0.2", "t_final = -0.2", "[fixed] t_final"),
        ('method = "random"', 'method = "sobol"', "[sample] method"),
        ("n = 3", "n = 0", "[sample] n"),
        (
            "model_m2_scale = [0.9, 1.1]",
            "model_m2_scale = [1.1, 0.9]",
            "[sample.ranges] model_m2_scale",
        ),
        (
            "model_m2_scale = [0.9, 1.1]",
            "model_m2_scale = [0.0, 1.1]",
            "[sample.ranges] model_m2_scale",
        ),
        ('metric = "force_error_max"', 'metric = "force"', "plot metric 'force'"),
        ("[fixed]", "[fixd]", "[fixd]"),
        ("[grid]\nkf = [0.0, 1.0]", "[grid]\nkf = [0.0, 1.0", "not valid TOML"),
    ],
)
def test_malformed_field_is_named(tmp_path, old, new, field):
    assert old in VALID
    path = _write(tmp_path, VALID.replace(old, new))
    with pytest.raises(StudyError) as info:
        load_study(path)
    msg = str(info.value)
    assert field in msg and str(path) in msg


def test_missing_required_fields_are_named(tmp_path):
    with pytest.raises(StudyError, match=r"\[study\] metrics: required"):
        load_study(_write(tmp_path, '[study]\nname = "s"\nbuilder = "planar_circle"\n'))
    with pytest.raises(StudyError, match="cannot read"):
        load_study(tmp_path / "nope.toml")


def test_parameter_clashing_with_a_table_column_is_rejected():
    with pytest.raises(StudyError, match="reserved"):
        Study("s", "planar_circle", ParameterSpace(fixed={"status": 1.0}), ["force_error"])


def test_run_key_changes_with_every_input():
    base = ("s", "b", {"kf": 0.5}, 1, ["m"])
    k = run_key(*base)
    variants = [
        ("t", "b", {"kf": 0.5}, 1, ["m"]),
        ("s", "c", {"kf": 0.5}, 1, ["m"]),
        ("s", "b", {"kf": 0.5000000000000001}, 1, ["m"]),
        ("s", "b", {"kf": 0.5}, 2, ["m"]),
        ("s", "b", {"kf": 0.5}, 1, ["n"]),
    ]
    assert len({k, *(run_key(*v) for v in variants)}) == 6


def test_run_key_is_the_same_in_another_process():
    code = (
        "from motionforce.sweep import run_key; "
        "print(run_key('s', 'b', {'kf': 0.1, 'm': 3}, 7, ['x']))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == run_key("s", "b", {"m": 3, "kf": 0.1}, 7, ["x"])


def test_a_value_allowed_only_with_another_parameter_loads_with_it(tmp_path):
    text = VALID.replace("t_final = 0.2", 't_final = 0.2\nmode = "sampled"\nwrench_noise = 0.1')
    study = load_study(_write(tmp_path, text))
    assert all(t.resolved["wrench_noise"] == 0.1 for t in study.tasks())
    with pytest.raises(StudyError, match='mode = "sampled"'):
        load_study(_write(tmp_path, VALID.replace("t_final = 0.2", "wrench_noise = 0.1")))
