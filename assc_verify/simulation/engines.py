"""The simulation engines, chosen by name from one registry with one signature.

A run's inputs are resolved once into a :class:`RunPlan`
(:func:`assc_verify.simulation.run.plan`); every engine is called as ``engine.run(plan)`` and returns a
:class:`~assc_verify.simulation.result.SimulationResult` whose ``diverged`` / ``diverged_at`` carry a
divergence as a status.

========= ============================================================ ===================================
name      what runs                                                    robots
========= ============================================================ ===================================
fast      the compiled engine (:mod:`~assc_verify.simulation.compiled_engine`): the robot's CasADi
          model, its closed-form IK where it has one (the paper's       any robot with a CasADi model
          circle on the paper's robot), else the Fourier series of its
          Newton IK
reference NumPy law, Pinocchio's ABA, Newton IK; sampled data, encoder  any robot
robot     the compiled engine with the Fourier series of the Newton IK  any robot with a CasADi model
          on every robot (on the paper's robot, a check of its closed
          form)
========= ============================================================ ===================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from assc_verify.control.laws import Controller
from assc_verify.errors import OptionError
from assc_verify.simulation.result import DivergenceError, SimulationResult
from assc_verify.simulation.scenario import Scenario

if TYPE_CHECKING:
    from assc_verify.robot import Robot


class EngineSupportError(OptionError):
    """An engine cannot run a robot (or a scenario option); the message says why and which engine can."""


@dataclass(frozen=True)
class RunPlan:
    """One run with its inputs resolved (build it with :func:`assc_verify.simulation.run.plan`).

    Attributes:
        controller: the law, its gains and initial weights.
        scenario: the run.
        robot: the :class:`~assc_verify.robot.Robot` (plant, model, angle map, task).
        engine: the engine that runs it (:func:`engine_for`).
        path: a periodic workspace path, or None for the robot's own.
    """

    controller: Controller
    scenario: Scenario
    robot: Robot
    engine: Engine
    path: Any = None

    def run(self, progress: Any = None) -> SimulationResult:
        """``engine.run(self)``: the run; a divergent one comes back with ``diverged`` set."""
        return self.engine.run(self, progress)


@dataclass(frozen=True)
class Engine:
    """A registered engine.

    Attributes:
        name: registry key.
        description: one line.
        why_not: robot -> None when supported, else the reason.
        runner: (plan, progress) -> SimulationResult.
    """

    name: str
    description: str
    why_not: Callable[[Any], str | None]
    runner: Callable[[RunPlan, Any], SimulationResult]

    def run(self, plan: RunPlan, progress: Any = None) -> SimulationResult:
        """Run a plan; a divergent run comes back with ``diverged`` set.

        ``progress`` (a callable taking one line) receives the engine's progress lines, where it has any.

        Raises:
            EngineSupportError: the engine does not support the plan's robot.
        """
        reason = self.why_not(plan.robot)
        if reason is not None:
            raise EngineSupportError("engine", self.name, f"cannot run {plan.robot.name}: {reason}")
        return self.runner(plan, progress)


def _any_robot(robot: Robot) -> str | None:
    return None


def _casadi_model(robot: Robot) -> str | None:
    from assc_verify.dynamics.user import UserModel

    if isinstance(robot.dynamics, UserModel):
        return "the robot's model is a NumPy closed form without a CasADi backend"
    return None


def partial_on_divergence(call: Callable[[], SimulationResult]) -> SimulationResult:
    """The reference engine raises on divergence with the logged part attached; hand the part back."""
    try:
        return call()
    except DivergenceError as exc:
        if exc.partial is None:  # pragma: no cover - the engine attaches it
            raise
        return exc.partial


def _compiled(name: str, reference: str) -> Callable[[RunPlan, Any], SimulationResult]:
    """The runner of a registry entry for the compiled engine: its reference kind and the name it reports."""

    def run(plan: RunPlan, progress: Any) -> SimulationResult:
        from assc_verify.simulation.compiled_engine import run_compiled

        return run_compiled(plan.controller, plan.scenario, plan.robot, plan.path, reference=reference, engine=name)

    return run


def _run_reference(plan: RunPlan, progress: Any) -> SimulationResult:
    from assc_verify.simulation.reference import run_reference

    return partial_on_divergence(
        lambda: run_reference(plan.controller, plan.scenario, robot=plan.robot, path=plan.path, progress=progress)
    )


ENGINES: dict[str, Engine] = {
    e.name: e
    for e in (
        Engine(
            "fast",
            "the robot's CasADi model compiled; its closed-form IK where it has one, else the Fourier series of its IK",
            _casadi_model,
            _compiled("fast", "auto"),
        ),
        Engine("reference", "NumPy law, Pinocchio ABA, Newton IK (any robot)", _any_robot, _run_reference),
        Engine(
            "robot",
            "the compiled engine with the Fourier series of the Newton IK on every robot",
            _casadi_model,
            _compiled("robot", "fourier"),
        ),
    )
}
"""Engine name -> :class:`Engine`."""


def get_engine(name: str) -> Engine:
    """The engine registered under ``name``.

    Raises:
        OptionError: unknown name (listing the registered ones).
    """
    if not isinstance(name, str) or name not in ENGINES:
        raise OptionError("engine", name, f"unknown; choose one of {', '.join(ENGINES)}")
    return ENGINES[name]


def engine_for(name: str | None, scenario: Scenario) -> Engine:
    """The engine a run takes, decided once: ``name`` (a key of :data:`ENGINES`), or by default the compiled
    engine (``fast``), which runs continuous and sampled-data control; a scenario with encoder quantisation
    takes the reference engine instead of the compiled one.

    Raises:
        OptionError: unknown name.
    """
    eng = get_engine("fast" if name is None else name)
    if eng.name == "fast" and scenario.quantization is not None:
        return get_engine("reference")
    return eng
