"""motionforce: hybrid motion/force control of manipulators in stiff contact.

Computed torque + projections on the motion and force subspaces (the paper's eqn 4.24),
for any URDF, any holonomic contact constraint, fixed or moving surfaces. Conventions
(units, frames, wrench signs) are documented once in :mod:`motionforce.conventions`.

Measurements of a run are in :mod:`motionforce.analysis`. Views (:mod:`motionforce.viz`,
:mod:`motionforce.plots`) are imported on demand: they pull in meshcat and matplotlib. The
applications (the paper reproduction, the worked examples' runner, the command line) are in
:mod:`motionforce.apps`, which this library never imports.
"""

from . import constraints, conventions, errors, force_loop, friction, paths, timing
from ._version import __version__
from .control_output import ControlOutput
from .controller import MotionForceController
from .errors import (
    ForceReferenceWarning,
    MotionForceError,
    MotionForceWarning,
    SampledForceLoopWarning,
)
from .filters import LowPassWrenchFilter, sampled_force_loop_pole
from .force_loop import SampledForceLoop, largest_stable_kf, sampled_force_loop
from .friction import CoulombViscous, FrictionEstimator, MeasuredFriction
from .gains import Gains
from .log import SimulationLog
from .lti import lti_error_solution
from .manifold import ConstraintManifold, ManifoldState, Partition
from .references import (
    ConstraintForce,
    FixedJoint,
    ForceReference,
    JointFunction,
    JointSample,
    MotionReference,
    WrenchFunction,
    ZeroForce,
)
from .robot import Robot, RobotState, WorkspaceDynamics
from .sensor import ForceTorqueSensor
from .simulation import Simulator
from .supervision import Supervision
from .task import ContactTask, TaskLog, run_task
from .task_space import TaskReference
from .urdf_tools import planar_arm_urdf

__all__ = [
    "ConstraintForce",
    "ConstraintManifold",
    "ContactTask",
    "ControlOutput",
    "CoulombViscous",
    "FixedJoint",
    "ForceReference",
    "ForceReferenceWarning",
    "FrictionEstimator",
    "ForceTorqueSensor",
    "Gains",
    "JointFunction",
    "JointSample",
    "LowPassWrenchFilter",
    "ManifoldState",
    "MeasuredFriction",
    "MotionForceController",
    "MotionForceError",
    "MotionForceWarning",
    "MotionReference",
    "Partition",
    "Robot",
    "RobotState",
    "SampledForceLoop",
    "SampledForceLoopWarning",
    "SimulationLog",
    "Simulator",
    "Supervision",
    "TaskLog",
    "TaskReference",
    "WorkspaceDynamics",
    "WrenchFunction",
    "ZeroForce",
    "__version__",
    "constraints",
    "conventions",
    "errors",
    "force_loop",
    "friction",
    "largest_stable_kf",
    "lti_error_solution",
    "paths",
    "planar_arm_urdf",
    "run_task",
    "sampled_force_loop",
    "sampled_force_loop_pole",
    "timing",
]
