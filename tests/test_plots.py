"""Plot helpers of :mod:`motionforce.plots`: layout (axes, lines) and PNG output."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from motionforce.apps.paper import PaperConfig, arm_poses, circle_points, lti_solution, simulate
from motionforce.errors import ShapeError
from motionforce.log import SimulationLog
from motionforce.lti import LTIErrorSolution
from motionforce.plots import (
    LOG_FLOOR,
    plot_error_vs_lti,
    plot_forces,
    plot_path,
    plot_residual,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run() -> tuple[SimulationLog, LTIErrorSolution, PaperConfig]:
    cfg = PaperConfig(t_final=0.3)
    log = simulate(cfg)
    return log, lti_solution(log, cfg), cfg


def _png_ok(path: Path) -> None:
    assert path.is_file() and path.stat().st_size > 1000
    assert path.read_bytes()[:8] == PNG_MAGIC


def test_error_vs_lti_layout_and_png(run: tuple, tmp_path: Path) -> None:
    log, lti, _ = run
    fig = plot_error_vs_lti(log, lti, path=tmp_path / "e.png")
    assert isinstance(fig, Figure)
    ax_e, ax_d = fig.axes
    assert len(ax_e.get_lines()) == 2 and len(ax_d.get_lines()) == 1
    assert ax_d.get_yscale() == "log"
    np.testing.assert_array_equal(ax_e.get_lines()[0].get_ydata(), log.e[:, 0])
    np.testing.assert_array_equal(ax_e.get_lines()[1].get_ydata(), lti.e)
    assert np.all(ax_d.get_lines()[0].get_ydata() >= LOG_FLOOR)
    _png_ok(tmp_path / "e.png")


def test_forces_layout_and_png(run: tuple, tmp_path: Path) -> None:
    log, _, _ = run
    fig = plot_forces(log, path=tmp_path / "f.png")
    assert len(fig.axes) == log.wrench.shape[1] + 1 == 3
    for ax in fig.axes[:2]:
        assert len(ax.get_lines()) == 2
    assert len(fig.axes[2].get_lines()) == 1 and fig.axes[2].get_yscale() == "log"
    assert fig.axes[0].get_ylabel() == "f_x (N)" and fig.axes[1].get_ylabel() == "f_y (N)"
    np.testing.assert_array_equal(fig.axes[1].get_lines()[0].get_ydata(), log.wrench[:, 1])
    _png_ok(tmp_path / "f.png")
    with pytest.raises(ShapeError):
        plot_forces(log, desired=np.zeros((3, 2)))


def test_residual_layout_and_png(run: tuple, tmp_path: Path) -> None:
    log, _, _ = run
    fig = plot_residual(log, path=tmp_path / "r.png")
    ax_h, ax_l = fig.axes
    assert len(ax_h.get_lines()) == 2 * log.h.shape[1] == 2
    assert len(ax_l.get_lines()) == 1
    assert ax_h.get_yscale() == "log" and ax_l.get_yscale() == "log"
    _png_ok(tmp_path / "r.png")
    free = dataclasses.replace(log, h=np.zeros((log.t.size, 0)), hdot=np.zeros((log.t.size, 0)))
    with pytest.raises(ShapeError, match="no constraint rows"):
        plot_residual(free)


def test_path_layout_and_png(run: tuple, tmp_path: Path) -> None:
    log, _, cfg = run
    fig = plot_path(log, path=tmp_path / "p.png")
    (ax,) = fig.axes
    assert len(ax.get_lines()) == 3  # path, start, end
    _png_ok(tmp_path / "p.png")
    poses = arm_poses(log, cfg, count=4)
    assert poses.shape == (4, 3, 2)
    np.testing.assert_array_equal(poses[:, 0], 0.0)  # the base
    fig = plot_path(log, surface=circle_points(cfg), links=poses)
    assert len(fig.axes[0].get_lines()) == 1 + 4 + 3
    with pytest.raises(ShapeError):
        plot_path(log, plane=("x", "x"))
    with pytest.raises(ShapeError):
        plot_path(log, surface=np.zeros((5, 3)))
    with pytest.raises(ShapeError):
        plot_path(log, links=np.zeros((5, 2)))


def test_helpers_draw_into_a_given_figure(run: tuple) -> None:
    log, lti, _ = run
    fig = Figure()
    fig.subplots(3, 1)
    out = plot_error_vs_lti(log, lti, fig=fig, title="custom")
    assert out is fig and len(fig.axes) == 2  # cleared, then redrawn
    with pytest.raises(ShapeError):
        plot_error_vs_lti(log, lti, index=1)
    short = LTIErrorSolution(t=lti.t[:3], e=lti.e[:3], e_dot=lti.e_dot[:3], integral=lti.e[:3])
    with pytest.raises(ShapeError, match="samples"):
        plot_error_vs_lti(log, short)
