"""The paper's Section 5 example: a 2-link planar arm pressing on a circle while moving on it.

Same code path as ``motionforce paper``: the options are those of
:func:`motionforce.paper.add_arguments` (every :class:`~motionforce.paper.PaperConfig`
parameter) plus ``--no-show``; the run, the files (``trajectory.csv``, ``metrics.json``,
PNG plots in ``--out``) and the summary table come from
:func:`motionforce.paper.run_and_report`. Without ``--no-show`` the four plots are also
opened in matplotlib windows.

Run (about a minute with all the studies; ``--no-mismatch --no-moving-study`` for ~20 s)::

    python examples/paper_planar_arm.py --out out/paper --no-show
    python examples/paper_planar_arm.py --out out/paper_moving --moving --no-16prime
"""

from __future__ import annotations

import argparse
import sys

from motionforce import paper


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run and report; show the plots unless ``--no-show``."""
    parser = argparse.ArgumentParser(
        description="Reproduce the paper's Section 5 example (planar arm on a circle)."
    )
    paper.add_arguments(parser)
    parser.add_argument(
        "--no-show", action="store_true", help="headless: do not open the plot windows"
    )
    args = parser.parse_args(argv)
    config = paper.config_from_args(args)
    result, _ = paper.run_and_report(
        config, args.out, plots=not args.no_plots, replay=not args.no_replay
    )
    if not args.no_show:
        import matplotlib.pyplot as plt

        paper.figures(result, new_figure=lambda: plt.figure(figsize=(8, 6), layout="constrained"))
        plt.show()
    return 0


if __name__ == "__main__":
    sys.exit(main())
