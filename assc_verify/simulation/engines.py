"""The simulation engines, chosen by name from one registry with one signature.

Every engine is called as ``engine.run(controller, scenario, robot, path)``
and returns a :class:`~assc_verify.simulation.result.SimulationResult` whose
``diverged`` / ``diverged_at`` carry a divergence as a status.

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
from typing import Any

from assc_verify.control.laws import Controller
from assc_verify.errors import OptionError
from assc_verify.simulation.result import DivergenceError, SimulationResult
from assc_verify.simulation.scenario import Scenario


class EngineSupportError(OptionError):
    """An engine cannot run a robot (or a scenario option); the message says why and which engine can."""


@dataclass(frozen=True)
class Engine:
    """A registered engine.

    Attributes:
        name: registry key.
        description: one line.
        why_not: robot -> None when supported, else the reason.
        runner: (controller, scenario, robot, path, progress) -> SimulationResult.
    """

    name: str
    description: str
    why_not: Callable[[Any], str | None]
    runner: Callable[[Controller, Scenario, Any, Any, Any], SimulationResult]

    def run(
        self, controller: Controller, scenario: Scenario, robot: Any, path: Any = None, progress: Any = None
    ) -> SimulationResult:
        """Run one scenario; a divergent run comes back with ``diverged`` set.

        ``progress`` (a callable taking one line) receives the engine's progress lines, where it has any.

        Raises:
            EngineSupportError: the engine does not support this robot.
        """
        reason = self.why_not(robot)
        if reason is not None:
            raise EngineSupportError("engine", self.name, f"cannot run {robot.name}: {reason}")
        return self.runner(controller, scenario, robot, path, progress)


def _any_robot(robot: Any) -> str | None:
    return None


def _casadi_model(robot: Any) -> str | None:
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


def _run_fast(controller: Controller, scenario: Scenario, robot: Any, path: Any, progress: Any) -> SimulationResult:
    from assc_verify.simulation.compiled_engine import run_compiled

    return run_compiled(controller, scenario, robot, path)


def _run_reference(
    controller: Controller, scenario: Scenario, robot: Any, path: Any, progress: Any
) -> SimulationResult:
    from assc_verify.simulation.reference import run_reference

    return partial_on_divergence(lambda: run_reference(controller, scenario, robot=robot, path=path, progress=progress))


def _run_robot(controller: Controller, scenario: Scenario, robot: Any, path: Any, progress: Any) -> SimulationResult:
    from assc_verify.simulation.compiled_engine import run_compiled

    return run_compiled(controller, scenario, robot, path, reference="fourier", engine="robot")


ENGINES: dict[str, Engine] = {
    e.name: e
    for e in (
        Engine(
            "fast",
            "the robot's CasADi model compiled; its closed-form IK where it has one, else the Fourier series of its IK",
            _casadi_model,
            _run_fast,
        ),
        Engine("reference", "NumPy law, Pinocchio ABA, Newton IK (any robot)", _any_robot, _run_reference),
        Engine(
            "robot",
            "the compiled engine with the Fourier series of the Newton IK on every robot",
            _casadi_model,
            _run_robot,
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
    engine (``fast``); a scenario with sampled-data control or encoder quantisation takes the reference
    engine instead of the compiled one, which runs continuous control only.

    Raises:
        OptionError: unknown name.
    """
    eng = get_engine("fast" if name is None else name)
    if eng.name == "fast" and (scenario.control_period is not None or scenario.quantization is not None):
        return get_engine("reference")
    return eng
