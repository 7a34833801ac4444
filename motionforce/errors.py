"""Exceptions raised by motionforce.

Every error the package raises on purpose derives from :class:`MotionForceError`, so
``except motionforce.MotionForceError`` catches all of them. Each message names the bad
value, what was expected, and how to fix it.

Input errors also derive from :class:`ValueError` (or :class:`FileNotFoundError`) so that
generic code that catches those keeps working.

Every warning the package issues derives from :class:`MotionForceWarning`, so
``warnings.simplefilter("error", motionforce.MotionForceWarning)`` turns all of them into
errors and ``"ignore"`` silences all of them.
"""

from __future__ import annotations

__all__ = [
    "MotionForceError",
    "RobotModelError",
    "URDFNotFoundError",
    "URDFParseError",
    "FrameNotFoundError",
    "FloatingBaseError",
    "ShapeError",
    "NonFiniteError",
    "ConstraintError",
    "ConstraintOutputError",
    "PartitionError",
    "SingularPartitionError",
    "ConvergenceError",
    "ContactLostError",
    "GainError",
    "InvalidReferenceError",
    "SimulationError",
    "MeshcatServerError",
    "VisualizationError",
    "DerivativeCheckError",
    "ScenarioError",
    "PaperConfigError",
    "SimulationOptionError",
    "MotionForceWarning",
    "ForceReferenceWarning",
    "SampledForceLoopWarning",
    "ContactWarning",
    "SaturationWarning",
    "CompiledKernelWarning",
    "AnalysisError",
    "OutputPathError",
    "PlantModelError",
    "PlantOptionError",
    "MissingDependencyError",
    "StudyError",
    "SweepError",
    "FrictionModelError",
    "TorqueLimitError",
    "SensorError",
    "CalibrationError",
]


class MotionForceError(Exception):
    """Base class of every exception raised by motionforce."""


class RobotModelError(MotionForceError, ValueError):
    """The robot model cannot be used (bad source, bad option, unsupported joint)."""


class URDFNotFoundError(RobotModelError, FileNotFoundError):
    """A URDF path that does not exist, or an unknown example-robot-data name."""


class URDFParseError(RobotModelError):
    """A URDF file or string that Pinocchio cannot parse."""


class FrameNotFoundError(RobotModelError, KeyError):
    """A frame name that the model does not have; the message lists the closest names."""

    def __str__(self) -> str:  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class FloatingBaseError(RobotModelError):
    """The model has a floating (free-flyer) base; motionforce handles fixed-base arms."""


class ShapeError(MotionForceError, ValueError):
    """An array of the wrong shape (for example ``q`` of length != ``model.nq``)."""


class NonFiniteError(MotionForceError, ValueError):
    """An input or a user function's output contains NaN or inf."""


class ConstraintError(MotionForceError, ValueError):
    """A contact constraint that is ill-defined (bad parameters, too many equations)."""


class ConstraintOutputError(ConstraintError):
    """A user constraint function returned an array of the wrong shape or non-finite values."""


class PartitionError(MotionForceError):
    """The implicit-function partition ``q = [q1; q2]`` cannot be formed or kept."""


class SingularPartitionError(PartitionError):
    """``A2 = dh/dq2`` is singular (or too ill-conditioned) at the current configuration."""


class ConvergenceError(PartitionError):
    """Newton on ``h(q1, q2, t) = 0`` did not converge (e.g. the surface is out of reach)."""


class ContactLostError(MotionForceError):
    """The simulated contact would pull on the surface, or the constraint residual grew."""


class GainError(MotionForceError, ValueError):
    """Controller gains that are not positive, finite, or of the right size."""


class InvalidReferenceError(MotionForceError, ValueError):
    """A motion or force reference that is ill-formed, off the surface, or violates limits."""


class SimulationError(MotionForceError):
    """The simulation cannot proceed (e.g. a singular constrained mass matrix)."""


class MeshcatServerError(MotionForceError, RuntimeError):
    """The meshcat server could not be started, or was used after ``close()``."""


class VisualizationError(MotionForceError, ValueError):
    """An invalid view option (a rate, scale, frame rate or camera setting out of range, a
    viewer or scene argument of the wrong type)."""


class DerivativeCheckError(ConstraintError):
    """A constraint's analytic derivatives disagree with finite differences of its value."""


class ScenarioError(MotionForceError, ValueError):
    """An unknown example name or an out-of-range scenario option."""


class PaperConfigError(MotionForceError, ValueError):
    """A paper-reproduction parameter out of its range."""


# ---------------------------------------------------------------------------- warnings
class MotionForceWarning(UserWarning):
    """Base class of every warning issued by motionforce."""


class ForceReferenceWarning(MotionForceWarning):
    """The desired wrench had a component in the motion subspace; it was projected out."""


class SampledForceLoopWarning(MotionForceWarning):
    """``K_F >= 1`` in a sampled loop without a filter: the force loop is unstable."""


class ContactWarning(MotionForceWarning):
    """The simulated contact would pull on the surface, or the constraint residual grew
    (issued instead of :class:`ContactLostError` when the simulator is told to warn)."""


class SaturationWarning(MotionForceWarning):
    """Actuator torque limits were reached: the error law of eqn 4.20 does not hold then."""


class CompiledKernelWarning(MotionForceWarning):
    """The compiled kernel (``motionforce._cstep``) cannot be used here: it was not built
    (no C++ compiler at install time) or was built for another ``pin`` release. The
    controller runs its Python law (the reference implementation, slower); issued once."""


class SimulationOptionError(SimulationError, ValueError):
    """A :class:`~motionforce.Simulator` option or ``run()`` argument of the wrong type or out
    of its range (a step not > 0, a span shorter than one step, ``log_every < 1``, a plant
    whose joints differ from the controller's robot)."""


class AnalysisError(MotionForceError, ValueError):
    """A measurement asked of :mod:`motionforce.analysis` with inconsistent inputs (series
    of different lengths, a bad window, tolerance or wrench part)."""


class OutputPathError(MotionForceError, ValueError):
    """An output folder (``--out``) that cannot be created or written."""


# ---------------------------------------------------------------------------- plants (issue 12)
class PlantModelError(MotionForceError, ValueError):
    """A robot, tool or constraint that an independent plant (MuJoCo) cannot model: an
    unsupported joint type or surface; the message says what is supported."""


class PlantOptionError(MotionForceError, ValueError):
    """An out-of-range option of an independent plant (timestep, integrator, contact
    settings, noise, delay); the message names the value, the range and the fix."""


class MissingDependencyError(MotionForceError, ImportError):
    """An optional dependency (e.g. ``mujoco``, extra ``motionforce[mujoco]``) is not
    installed."""


# ---------------------------------------------------------------------- sweeps (issue 15)
class StudyError(MotionForceError, ValueError):
    """A study definition (a study file, a parameter space, a builder's parameters, a metric
    name) that cannot be run; the message names the field. Raised before any run starts."""


class SweepError(MotionForceError, RuntimeError):
    """A sweep that cannot proceed as asked (a missing optional dependency, an executor that
    cannot be reached, a cache directory that cannot be written)."""


# ------------------------------------------------------ contact task and supervision (issue 14)
class TaskOptionError(MotionForceError, ValueError):
    """A contact task (:mod:`motionforce.task`) or supervision option out of range: a phase
    setting, a path on another surface, a run-loop argument; the message names the value."""


class SupervisionError(MotionForceError):
    """A detection of :mod:`motionforce.supervision` with ``reaction="raise"``; its
    ``detection`` attribute (when set) is the :class:`~motionforce.supervision.Detection`."""

    detection: object = None


class ContactLossError(SupervisionError, ContactLostError):
    """The contact was lost in a contact phase (the normal force stayed below the threshold,
    or ``|h|`` went beyond its tolerance)."""


class ImplausibleWrenchError(SupervisionError):
    """The force reading is impossible on a unilateral contact (a pull beyond the
    threshold): a sensor sign or frame error, or an uncompensated tool weight."""


class NoContactError(SupervisionError):
    """The guarded approach reached its end without touching the surface."""


class SupervisionWarning(MotionForceWarning):
    """A detection of :mod:`motionforce.supervision` that the task reacted to (hold or
    retract); the task's events have the record."""


class ContactLossWarning(SupervisionWarning, ContactWarning):
    """The contact was lost in a contact phase; the task reacted as configured."""


class ImplausibleWrenchWarning(SupervisionWarning):
    """An implausible force reading (a pull on a unilateral contact); the task reacted."""


class NoContactWarning(SupervisionWarning):
    """The guarded approach ended without contact; the task reacted."""


__all__ += [
    "TaskOptionError",
    "SupervisionError",
    "ContactLossError",
    "ImplausibleWrenchError",
    "NoContactError",
    "SupervisionWarning",
    "ContactLossWarning",
    "ImplausibleWrenchWarning",
    "NoContactWarning",
]


# ------------------------------------------------------- real contacts, controller (issue 13)
class FrictionModelError(MotionForceError, ValueError):
    """A friction compensation option of the controller (``friction=``), or a friction
    model's coefficient or measurement, out of its range; the message names the value."""


class TorqueLimitError(MotionForceError, ValueError):
    """Controller effort limits (``torque_limits=``) of the wrong kind, size or sign."""


# ---------------------------------------------------------------- F/T sensor (issue 14)
class SensorError(MotionForceError, ValueError):
    """A force/torque sensor argument out of its range (a tool mass, centre of mass, bias,
    sign, mounting offset, rate, delay or noise; a reading or pose of the wrong shape or of
    another sensor); the message names the value, what was expected and the fix."""


class CalibrationError(SensorError):
    """:func:`motionforce.sensor.calibrate` cannot identify the tool and the bias: too few
    poses, a degenerate pose set (the message says which parameters are missing and which
    poses to add), or a negative identified mass (a flipped sensor sign)."""


# ------------------------------------------------- compiled SymbolicConstraint (issue 11)
class CompilationError(MotionForceError, RuntimeError):
    """The C code of a :class:`~motionforce.constraints.SymbolicConstraint` cannot be
    compiled or loaded (no C compiler, a compiler error, an unloadable library); the message
    says which. The constraint itself still works (its terms are then evaluated in Python)."""


class CompilationWarning(MotionForceWarning):
    """A compiled controller calls a :class:`~motionforce.constraints.SymbolicConstraint`
    back in Python for its terms each step, because its C code could not be built (the
    reason is in the message; given once per reason): the results are the same, slower.
    Install a C compiler (the one Python was built with, ``sysconfig`` ``CC``) to fix it."""


__all__ += ["CompilationError", "CompilationWarning"]
