"""Scenario builders: what one run of a study simulates, and which parameters it takes.

A :class:`Builder` wraps a user callable ``build(params, seed)`` that returns a
:class:`Trial` (or a bare ``() -> SimulationLog`` callable), and declares the parameters it
accepts (:class:`Param`: default, unit, admissible bounds or choices). A study checks every
parameter against the builder before any run: an unknown name or a value out of bounds is a
:class:`~motionforce.errors.StudyError`. A plant model is one more parameter of the builder
(e.g. ``plant = "simulator"``), so a builder that drives another engine declares the
parameters that engine can model (friction, contact stiffness, sensor noise, delay) and the
others reject them.

Two builders are registered here, on the public core API, both cheap (a run is well under a
second) and by default on the package's constrained-dynamics :class:`~motionforce.Simulator`
(which models masses, the surface's position and the gains, not friction or a contact
stiffness). Both take the simulation mode, and in sampled mode a force-sensor model
(:class:`SensedController`): ``wrench_noise`` (seeded Gaussian, N) and ``delay`` (periods):

* ``planar_circle``: the paper's 2-link planar arm (``l = 1`` m) keeping its tip inside the
  circle ``x^2 + y^2 = l^2 + ...``, ``y_D(t) = 0.5 l sin t``, radial force
  ``alpha (l^2 + y^2) / l^3 [x, y]`` at the actual tip, triple error pole, ``K_F``; the plant's
  masses and the controller's model masses are separate parameters (the mass error), and
  ``surface_offset`` moves the real circle's radius.
* ``panda_plane``: the Panda pressing on a horizontal plane through its reference pose while
  its hand follows a circle (task-space reference); the plant's link masses and inertias are
  scaled by ``plant_mass_scale`` (the controller keeps the nominal model) and the real plane
  is raised by ``surface_offset``. ``plant = "mujoco"`` runs it on
  :class:`~motionforce.plants.mujoco.MujocoPlant` (a 15 mm tool sphere; MuJoCo installed,
  ``mode = "sampled"``) with the MuJoCo-only contact parameters ``friction`` (mu, with
  ``solreffriction = (0.1, 1)``), ``contact_timeconst`` / ``contact_dampratio`` (solref:
  stiffness and damping), ``contact_dmin`` (solimp) and ``mujoco_timestep``; with
  ``plant = "simulator"`` (rigid, frictionless) a value other than theirs of "not modelled"
  is a :class:`StudyError` before any run.

The paper's own task is the ``paper`` builder of :mod:`motionforce.apps.paper.studies`
(registered when that module is imported).

Users register their own with :func:`register` or point a study file at
``"package.module:attribute"`` (:func:`get_builder`).
"""

from __future__ import annotations

import functools
import importlib
import math
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from .._validation import FloatArray
from ..constraints import Circle, Plane
from ..controller import MotionForceController
from ..errors import StudyError
from ..gains import Gains
from ..log import SimulationLog
from ..paths import circle_on_plane
from ..references import ConstraintForce, JointFunction, WrenchFunction
from ..robot import Robot
from ..simulation import Simulator
from ..task_space import TaskReference
from ..urdf_tools import planar_arm_urdf
from .space import Value

__all__ = [
    "Builder",
    "Param",
    "SensedController",
    "Trial",
    "builder_names",
    "get_builder",
    "register",
]


@dataclass(frozen=True)
class Param:
    """A parameter a builder accepts.

    Args:
        default: the value when a study does not set it; its type is the parameter's type
            (``float``, ``int``, ``str`` or ``bool``; an int is accepted for a float).
        doc: what it is, for ``describe()`` and error messages.
        unit: SI unit (``""`` for dimensionless).
        low, high: inclusive admissible bounds of a number (None: unbounded).
        choices: the admissible values of a string parameter.
    """

    default: Value
    doc: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None

    def check(self, name: str, value: Any) -> Value:
        """``value`` converted to the parameter's type, or a :class:`StudyError`."""
        kind = type(self.default)
        if kind is bool:
            if not isinstance(value, bool):
                raise StudyError(f"parameter {name!r} must be true or false, got {value!r}.")
            return value
        if kind is str:
            if not isinstance(value, str):
                raise StudyError(f"parameter {name!r} must be a string, got {value!r}.")
            if self.choices is not None and value not in self.choices:
                raise StudyError(
                    f"parameter {name!r} must be one of {list(self.choices)}, got {value!r}."
                )
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise StudyError(
                f"parameter {name!r} must be a number ({self.unit or 'dimensionless'}), got "
                f"{value!r}."
            )
        if kind is int:
            if float(value) != int(value):
                raise StudyError(f"parameter {name!r} must be an integer, got {value!r}.")
            out: float | int = int(value)
        else:
            out = float(value)
        if not math.isfinite(out):
            raise StudyError(f"parameter {name!r} must be finite, got {value!r}.")
        if (self.low is not None and out < self.low) or (self.high is not None and out > self.high):
            raise StudyError(
                f"parameter {name!r} = {value!r} is outside its range [{self.low}, {self.high}]"
                f"{' ' + self.unit if self.unit else ''} ({self.doc})."
            )
        return out


@dataclass(frozen=True)
class Trial:
    """One built run.

    Attributes:
        simulate: ``() -> SimulationLog``, runs the simulation.
        gains: the controller's gains (for metrics that compare with the LTI law).
        info: anything else a metric may need (e.g. the nominal normal force, N).
    """

    simulate: Callable[[], SimulationLog]
    gains: Gains | None = None
    info: Mapping[str, Any] = field(default_factory=dict)


BuildFunction = Callable[[Mapping[str, Value], int], Trial | Callable[[], SimulationLog]]


@dataclass(frozen=True)
class Builder:
    """A named scenario builder and the parameters it declares.

    Args:
        name: the name studies refer to.
        build: ``(params, seed) -> Trial`` (or ``-> () -> SimulationLog``). ``params`` holds
            every declared parameter (defaults filled in); ``seed`` is the run's seed, for
            builders with random elements. Must be picklable (a module-level function) to
            run in other processes.
        parameters: ``{name: Param}``.
        doc: one line for listings.
        check: optional ``check(resolved_params)`` for rules across parameters, raising
            :class:`StudyError`; e.g. with a ``plant`` parameter (``"simulator"`` or
            ``"mujoco"``), that ``friction`` is 0 unless the plant models it. It runs when
            a study is defined, so before any run.
    """

    name: str
    build: BuildFunction
    parameters: Mapping[str, Param]
    doc: str = ""
    check: Callable[[Mapping[str, Value]], None] | None = None

    def check_value(self, name: str, value: Any) -> Value:
        """One parameter's value checked against its declaration (not the cross-parameter
        ``check``, which needs every value).

        Raises:
            StudyError: a name the builder does not declare, or a bad value.
        """
        self._known([name])
        return self.parameters[name].check(name, value)

    def _known(self, names: Any) -> None:
        unknown = [k for k in names if k not in self.parameters]
        if unknown:
            raise StudyError(
                f"builder {self.name!r} has no parameter {unknown[0]!r}; it accepts "
                f"{sorted(self.parameters)}. A plant property it cannot model (e.g. friction "
                "or contact stiffness on the constrained-dynamics Simulator) needs a builder "
                "that declares it."
            )

    def resolve(self, params: Mapping[str, Any]) -> dict[str, Value]:
        """Every declared parameter: ``params`` checked, defaults for the rest.

        Raises:
            StudyError: a name the builder does not declare, or a bad value.
        """
        self._known(params)
        out: dict[str, Value] = {}
        for name, spec in self.parameters.items():
            out[name] = spec.check(name, params[name]) if name in params else spec.default
        if self.check is not None:
            self.check(out)
        return out

    def __call__(self, params: Mapping[str, Any], seed: int) -> Trial:
        """Build one run: ``params`` resolved, then ``build``; a bare callable is wrapped."""
        made = self.build(self.resolve(params), int(seed))
        if isinstance(made, Trial):
            return made
        if callable(made):
            return Trial(simulate=made)
        raise StudyError(
            f"builder {self.name!r} returned {type(made).__name__}; it must return a Trial or "
            "a callable () -> SimulationLog."
        )


_REGISTRY: dict[str, Builder] = {}


def register(builder: Builder) -> Builder:
    """Add a builder under ``builder.name`` (replacing one of that name); returns it."""
    if not isinstance(builder, Builder):
        raise StudyError(f"register() takes a Builder, got {type(builder).__name__}.")
    _REGISTRY[builder.name] = builder
    return builder


def builder_names() -> list[str]:
    """The registered builders' names, sorted."""
    return sorted(_REGISTRY)


def get_builder(name: str) -> Builder:
    """A registered builder, or ``"module:attribute"`` naming a :class:`Builder` object.

    Raises:
        StudyError: an unknown name, a module that cannot be imported, or an attribute that
            is not a Builder.
    """
    if not isinstance(name, str) or not name:
        raise StudyError(f"builder must be a non-empty string, got {name!r}.")
    if name in _REGISTRY:
        return _REGISTRY[name]
    if ":" not in name:
        raise StudyError(
            f"unknown builder {name!r}; registered builders: {builder_names()}. A builder of "
            "your own is given as 'package.module:attribute'."
        )
    module_name, _, attr = name.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise StudyError(
            f"builder {name!r}: cannot import module {module_name!r} ({exc})."
        ) from None
    obj = getattr(module, attr, None)
    if not isinstance(obj, Builder):
        raise StudyError(
            f"builder {name!r}: {module_name}.{attr} is "
            f"{'missing' if obj is None else type(obj).__name__}, expected a "
            "motionforce.sweep.Builder (a build function with its declared parameters)."
        )
    return obj


# ------------------------------------------------------------------ sensor model
class SensedController(MotionForceController):
    """A controller fed by a modelled force sensor (for sampled-mode studies).

    :meth:`compute` receives the wrench the plant exerts at the sample instant and hands
    the law the one measured ``delay`` periods earlier (the first one while the buffer
    fills), plus Gaussian noise of standard deviation ``noise`` (N or N m, independent per
    workspace component) drawn from a generator seeded with ``seed``. :meth:`reset`
    (called by ``Simulator.run``) empties the buffer and reseeds, so a run is reproducible.
    Every other argument is :class:`~motionforce.MotionForceController`'s.
    """

    def __init__(
        self, *args: Any, noise: float = 0.0, delay: int = 0, seed: int = 0, **kwargs: Any
    ) -> None:
        super().__init__(*args, **kwargs)
        if not (math.isfinite(noise) and noise >= 0):
            raise StudyError(f"sensor noise must be a standard deviation >= 0, got {noise!r}.")
        if not isinstance(delay, int) or delay < 0:
            raise StudyError(f"sensor delay must be an integer >= 0 periods, got {delay!r}.")
        self._noise, self._delay, self._seed = float(noise), delay, int(seed)
        self._buffer: deque[FloatArray] = deque()
        self._rng = np.random.default_rng(self._seed)

    def reset(self) -> None:
        super().reset()
        self._buffer.clear()
        self._rng = np.random.default_rng(self._seed)

    def compute(self, t: float, q: Any, v: Any, wrench: Any | None = None) -> FloatArray:
        if wrench is None:
            return super().compute(t, q, v, wrench)
        self._buffer.append(np.array(wrench, dtype=float))
        if len(self._buffer) > self._delay + 1:
            self._buffer.popleft()
        w = self._buffer[0]
        if self._noise:
            w = w + self._noise * self._rng.standard_normal(w.shape)
        return super().compute(t, q, v, w)


def _check_sensor(p: Mapping[str, Value]) -> None:
    if p["mode"] != "sampled" and (p["wrench_noise"] != 0.0 or p["delay"] != 0):
        raise StudyError(
            f"wrench_noise = {p['wrench_noise']} and delay = {p['delay']} model the force "
            'sensor of a sampled loop: set mode = "sampled" (the continuous mode has no '
            "measurement instants)."
        )


# ------------------------------------------------------------------ shared parameters
def _gain_params(pole: float, kf: float) -> dict[str, Param]:
    return {
        "pole": Param(pole, "triple closed-loop error pole of eqn 4.20", "1/s", high=-1e-6),
        "kf": Param(kf, "force feedback gain K_F (eqn 4.22)", "", low=0.0),
    }


def _sim_params(t_final: float, dt: float) -> dict[str, Param]:
    return {
        "mode": Param("continuous", "simulation mode", choices=("continuous", "sampled")),
        "t_final": Param(t_final, "simulated time", "s", low=1e-6),
        "dt": Param(dt, "RK4 step (continuous mode)", "s", low=1e-6, high=0.1),
        "control_period": Param(1e-3, "controller period (sampled mode)", "s", low=1e-6),
        "substeps": Param(4, "plant RK4 steps per control period (sampled mode)", "", low=1),
        "wrench_noise": Param(
            0.0, "std of seeded Gaussian noise on each measured wrench component", "N", low=0.0
        ),
        "delay": Param(0, "measurement delay of the force sensor", "periods", low=0),
    }


def _sensor(p: Mapping[str, Value], seed: int) -> dict[str, Any]:
    # the sensor's generator is apart from the initial-error one (same run seed)
    return {"noise": float(p["wrench_noise"]), "delay": int(p["delay"]), "seed": seed + 1}


def _simulator(ctrl: MotionForceController, p: Mapping[str, Value], **kw: Any) -> Simulator:
    return Simulator(
        ctrl,
        mode="sampled" if p["mode"] == "sampled" else "continuous",
        dt=float(p["dt"]),
        control_period=float(p["control_period"]),
        substeps=int(p["substeps"]),
        **kw,
    )


# ------------------------------------------------------------------ planar_circle
@functools.lru_cache(maxsize=64)
def _planar_robot(m1: float, m2: float, gravity: float) -> Robot:
    text = planar_arm_urdf(2, lengths=1.0, masses=[m1, m2])
    return Robot.from_urdf(text, "ee", workspace="xy", gravity=(0.0, -gravity, 0.0))


def _planar_reference(t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    # y_D = 0.5 sin t on the branch q2 = -2 pi / 3 (the paper's eqns 5.6-5.8, l = 1)
    s = 0.5 * math.sin(t)
    phi = math.asin(s)
    q1d = 0.5 * math.cos(t) / math.cos(phi)
    q1dd = (-s + math.sin(phi) * q1d * q1d) / math.cos(phi)
    return (
        np.array([math.pi / 3 + phi, -2 * math.pi / 3]),
        np.array([q1d, 0.0]),
        np.array([q1dd, 0.0]),
    )


@dataclass(frozen=True)
class _RadialForce:
    """``alpha (l^2 + y^2) / l^3 [x, y]`` (N) at the actual tip, ``l = 1`` m."""

    alpha: float

    def __call__(self, placement: pin.SE3, t: float) -> FloatArray:
        x, y = float(placement.translation[0]), float(placement.translation[1])
        scale = self.alpha * (1.0 + y * y)
        return np.array([scale * x, scale * y])


def _build_planar_circle(p: Mapping[str, Value], seed: int) -> Trial:
    g = float(p["gravity"])
    plant = _planar_robot(float(p["plant_m1"]), float(p["plant_m2"]), g)
    model = _planar_robot(
        float(p["plant_m1"]) * float(p["model_m1_scale"]),
        float(p["plant_m2"]) * float(p["model_m2_scale"]),
        g,
    )
    gains = Gains.from_poles([float(p["pole"])] * 3, kf=float(p["kf"]))
    ctrl = SensedController(
        model,
        Circle(radius=1.0, side="inside"),
        JointFunction(_planar_reference, 2),
        WrenchFunction(_RadialForce(float(p["alpha"]))),
        gains,
        partition=["joint2"],
        manifold_options={"auto_repartition": False},
        **_sensor(p, seed),
    )
    surface = Circle(radius=1.0 + float(p["surface_offset"]), side="inside")
    rng = np.random.default_rng(seed)
    e0 = float(p["e0"]) + float(p["e0_spread"]) * float(rng.standard_normal())
    qD, vD, _ = _planar_reference(0.0)
    q0, v0 = ctrl.manifold.project([qD[0] - e0, qD[1]], 0.0, vD) if ctrl.manifold else (qD, vD)
    if float(p["surface_offset"]) != 0.0:
        from ..manifold import ConstraintManifold

        q0, v0 = ConstraintManifold(plant, surface).project(q0, 0.0, v0)
    sim = _simulator(ctrl, p, plant=plant, constraint=surface)
    t_final = float(p["t_final"])
    return Trial(
        simulate=functools.partial(sim.run, q0, v0, t_final),
        gains=gains,
        info={"t_final": t_final},
    )


register(
    Builder(
        "planar_circle",
        _build_planar_circle,
        {
            **_gain_params(-5.0, 0.5),
            "plant_m1": Param(1.0, "plant's point mass at the end of link 1", "kg", low=1e-6),
            "plant_m2": Param(1.0, "plant's point mass at the end of link 2", "kg", low=1e-6),
            "model_m1_scale": Param(1.0, "controller's m1 / plant's m1", "", low=1e-6),
            "model_m2_scale": Param(1.0, "controller's m2 / plant's m2", "", low=1e-6),
            "alpha": Param(5.0, "force scale of the radial desired wrench", "N"),
            "gravity": Param(9.81, "gravity along -y", "m/s^2"),
            "e0": Param(-0.1, "initial error q1D(0) - q1(0)", "rad", low=-0.5, high=0.5),
            "e0_spread": Param(0.0, "std of a seeded random addition to e0", "rad", low=0.0),
            "surface_offset": Param(
                0.0, "real circle radius minus the controller's (1 m)", "m", low=-0.2, high=0.2
            ),
            **_sim_params(2.0, 2e-3),
        },
        "paper's planar arm on a circle (plant masses, model mass error, gains, offset)",
        check=_check_sensor,
    )
)


# ------------------------------------------------------------------ panda_plane
@functools.lru_cache(maxsize=1)
def _panda() -> Robot:
    return Robot.from_example(
        "panda", "panda_hand", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
    )


@functools.lru_cache(maxsize=16)
def _panda_scaled(scale: float) -> Robot:
    return _panda().with_scaled_inertias(scale)


@functools.lru_cache(maxsize=16)
def _panda_reference(radius: float, duration: float) -> tuple[Plane, TaskReference]:
    robot = _panda()
    p = np.asarray(robot.state_at(robot.q_ref).position, dtype=float)
    plane = Plane(point=p, normal=(0.0, 0.0, 1.0))
    path = circle_on_plane(p - np.array([radius, 0.0, 0.0]), (0.0, 0.0, 1.0), radius)
    return plane, TaskReference(robot, plane, path, duration, orientation="normal")


#: Parameters only the MuJoCo plant models, with the value that means "not modelled".
_MUJOCO_ONLY = {
    "friction": 0.0,
    "contact_timeconst": 0.002,
    "contact_dampratio": 1.0,
    "contact_dmin": 0.99,
}


def _check_panda(p: Mapping[str, Value]) -> None:
    _check_sensor(p)
    if p["plant"] == "simulator":
        changed = [k for k, off in _MUJOCO_ONLY.items() if p[k] != off]
        if changed:
            raise StudyError(
                f"{changed[0]} = {p[changed[0]]} is a property of the MuJoCo contact; the "
                'constrained-dynamics Simulator (plant = "simulator") has a rigid, frictionless '
                'contact. Set plant = "mujoco" (and mode = "sampled"), or remove '
                f"{changed[0]!r}."
            )
        return
    if p["mode"] != "sampled":
        raise StudyError(
            'plant = "mujoco" runs a sampled loop (the controller at control_period against '
            'MuJoCo steps): set mode = "sampled".'
        )
    import importlib.util

    if importlib.util.find_spec("mujoco") is None:
        raise StudyError(
            'plant = "mujoco" needs MuJoCo, which is not installed: pip install '
            "'motionforce[mujoco]' (or pip install mujoco), or use plant = \"simulator\"."
        )


def _run_mujoco(
    plant: Robot,
    surface: Plane,
    ctrl: MotionForceController,
    p: Mapping[str, Value],
    q0: FloatArray,
    v0: FloatArray,
    t_final: float,
    t0: float,
) -> SimulationLog:
    from ..plants import ContactSettings, ToolSphere
    from ..plants.mujoco import MujocoPlant

    mu = float(p["friction"])
    contact = ContactSettings(
        solref=(float(p["contact_timeconst"]), float(p["contact_dampratio"])),
        solimp=(float(p["contact_dmin"]), 0.999, 0.001, 0.5, 2.0),
        friction=mu,
        solreffriction=(0.1, 1.0) if mu > 0 else None,
    )
    mj = MujocoPlant(
        plant, surface, ToolSphere(0.015), contact=contact, timestep=float(p["mujoco_timestep"])
    )
    return mj.run(ctrl, t_final, control_period=float(p["control_period"]), q0=q0, v0=v0, t0=t0)


def _build_panda_plane(p: Mapping[str, Value], seed: int) -> Trial:
    model = _panda()
    plant = _panda_scaled(float(p["plant_mass_scale"]))
    plane, ref = _panda_reference(float(p["radius"]), float(p["duration"]))
    gains = Gains.from_poles([float(p["pole"])] * 3, kf=float(p["kf"]))
    force = float(p["force"])
    ctrl = SensedController(
        model,
        plane,
        ref,
        ConstraintForce(force, ramp_time=float(p["ramp_time"])),
        gains,
        **_sensor(p, seed),
    )
    offset = float(p["surface_offset"])
    surface = Plane(point=plane.point + np.array([0.0, 0.0, offset]), normal=(0.0, 0.0, 1.0))
    start = ref.sample(ref.t0)
    rng = np.random.default_rng(seed)
    e0 = float(p["e0"]) + float(p["e0_spread"]) * float(rng.standard_normal())
    q = np.asarray(pin.integrate(model.model, start.q, np.full(model.nv, -e0)), dtype=float)
    from ..manifold import ConstraintManifold

    t_final = min(float(p["t_final"]), ref.t0 + ref.duration)
    info = {"t_final": t_final, "normal_force": force}
    if p["plant"] == "mujoco":
        run = functools.partial(_run_mujoco, plant, surface, ctrl, p, q, start.v, t_final, ref.t0)
        return Trial(simulate=run, gains=gains, info=info)
    q0, v0 = ConstraintManifold(plant, surface).project(q, ref.t0, start.v)
    sim = _simulator(ctrl, p, plant=plant, constraint=surface)
    return Trial(
        simulate=functools.partial(sim.run, q0, v0, t_final, t0=ref.t0), gains=gains, info=info
    )


register(
    Builder(
        "panda_plane",
        _build_panda_plane,
        {
            **_gain_params(-20.0, 0.5),
            "plant_mass_scale": Param(
                1.0, "plant's link masses and inertias / the controller's", "", low=0.05
            ),
            "force": Param(10.0, "normal force pressed into the plane", "N", low=0.0),
            "ramp_time": Param(0.05, "force ramp-in time", "s", low=0.0),
            "radius": Param(0.05, "radius of the circle the hand follows", "m", low=1e-3, high=0.2),
            "duration": Param(2.0, "time to go once round the circle", "s", low=0.1),
            "e0": Param(0.0, "initial error on every independent joint", "rad", low=-0.2, high=0.2),
            "e0_spread": Param(0.0, "std of a seeded random addition to e0", "rad", low=0.0),
            "surface_offset": Param(
                0.0, "real plane height minus the controller's", "m", low=-0.02, high=0.02
            ),
            **_sim_params(0.3, 1e-3),
            "plant": Param(
                "simulator",
                "the plant: the constrained-dynamics Simulator or MuJoCo (sampled mode)",
                choices=("simulator", "mujoco"),
            ),
            "friction": Param(
                0.0,
                "MuJoCo only: sliding friction coefficient mu of the tool",
                "",
                low=0.0,
                high=2.0,
            ),
            "contact_timeconst": Param(
                0.002,
                "MuJoCo only: solref time constant of the contact (stiffness)",
                "s",
                low=2e-4,
                high=0.1,
            ),
            "contact_dampratio": Param(
                1.0, "MuJoCo only: solref damping ratio of the contact", "", low=0.05, high=10.0
            ),
            "contact_dmin": Param(
                0.99, "MuJoCo only: solimp dmin of the contact", "", low=0.5, high=0.99
            ),
            "mujoco_timestep": Param(
                1e-3, "MuJoCo step (plant = mujoco)", "s", low=1e-5, high=1e-2
            ),
        },
        "Panda pressing on a plane along a circle (plant mass scale, gains, plane offset; "
        "plant = simulator or mujoco with friction and contact stiffness)",
        check=_check_panda,
    )
)
