"""Applications built on the motionforce library: the paper reproduction and the worked
examples, with the ``motionforce`` command line.

* :mod:`motionforce.apps.paper`: the paper's Section 5 example (``motionforce paper``);
* :mod:`motionforce.apps.examples`: the worked examples' shared runner (``motionforce
  example NAME``);
* :mod:`motionforce.apps.cli`: the ``motionforce`` command (``inspect``, ``paper``,
  ``example``).

The library core (robot, constraints, manifold, references, task space, controller,
filters, gains, LTI law, simulation, analysis, views) never imports this package; the
apps import the core only through its public modules. They pull in matplotlib and, for
the replay page, meshcat.
"""

__all__ = ["cli", "examples", "paper"]
