"""Beyond the paper: its simulation claims judged on another robot, and the robot's task.

The questions of :mod:`assc_verify.claims.simulation`, asked of the library's n-joint laws on any robot with a
task to follow (the paper's circle moved to its tool): does ASSC with the paper's gains keep the loop bounded, and
does it track better than ASC (with the paper's gains and with gains scaled to the robot)?  Claim ids carry the
robot: ``beyond.<robot>.<claim>``; :func:`simulation_part` declares them for one robot.  The model and stability
claims on another robot are the paper's own parts (:mod:`assc_verify.claims.model`,
:mod:`assc_verify.claims.stability`), asked of the robot in hand.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from assc_verify.claims.core import CONFIRMED, REFUTED, ClaimSpec, Judgement, Part
from assc_verify.claims.rules import ClaimRules


def stem(robot: Any) -> str:
    """The robot's part of its claims' ids."""
    return str(robot.name).replace("/", "_")


def robot_scenario(duration: float, seed: int = 0) -> Any:
    """The paper's scenario on another robot, over ``duration`` [s]: the load change at 30 s (at half the run in
    a shorter one), errors measured from 10 s (from half the run)."""
    from assc_verify.simulation.scenario import Scenario

    load_time = 30.0 if duration > 30.0 else duration / 2
    return Scenario(duration=duration, load_time=load_time, seed=seed, convergence_time=min(10.0, duration / 2))


def gain_scale(robot: Any, K: float, step: float) -> float:
    """rho = lambda_min(M(home)) / (K h): the largest factor that keeps K h / lambda_min(M) <= 1 at the step h (a
    third of RK4's real-axis stability limit).  The paper's K = K I acts on every joint alike, so the lightest
    joint (a wrist) caps it."""
    M = robot.rigid_body.mass_matrix(robot.home)
    w, v = np.linalg.eigh(M)
    if not w[0] > 1e-12 * max(float(w[-1]), 1e-300):  # a joint that moves no mass: no gain is stable for it
        from assc_verify.errors import StructureError

        j = int(np.argmax(np.abs(v[:, 0])))
        raise StructureError(
            robot.source, f"M is singular at the home pose (lambda_min = {w[0]:.3g} kg m^2): joint "
            f"{robot.joint_names[j]} moves no mass (the links past it have zero mass and inertia); lock it or give "
            "its link an inertia"
        )  # fmt: skip
    return float(w[0]) / (K * step)


def scaled(controller: Any, rho: float) -> Any:
    """The controller with K, K2 and beta0 (where it has them) times rho; every other gain the paper's."""
    g = controller.gains
    kw = {k: getattr(g, k) * rho for k in ("K", "K2", "beta0") if hasattr(g, k)}
    return dataclasses.replace(controller, gains=dataclasses.replace(g, **kw))


@dataclass(frozen=True)
class Outcome:
    """One run on the robot: whether it diverged, and its max ||e|| after the convergence time [rad] (None if
    the run ended before it)."""

    diverged: bool
    max_after: float | None


@dataclass(frozen=True)
class RobotSimulationEvidence:
    """What the simulation claims on another robot read.

    Attributes:
        duration, convergence_time: the scenario's [s].
        gain_scale: rho of :func:`gain_scale`.
        assc_paper, asc_paper, assc_scaled, asc_scaled: ASSC and ASC with the paper's and with scaled gains.
    """

    duration: float
    convergence_time: float
    gain_scale: float
    assc_paper: Outcome
    asc_paper: Outcome
    assc_scaled: Outcome
    asc_scaled: Outcome


@dataclass(frozen=True)
class RobotSimulationStudy:
    """:func:`measure_simulation`'s Evidence with the runs (label -> Run), the scenario and the circle, the tool's
    path of ASSC's and ASC's runs after the load change and 400 points of the circle [m], and the paper's own
    simulation claims' evidence on the robot (:func:`assc_verify.claims.simulation.measure` on its closed loop,
    the paper's 50 s scenario and seeds), or None where it was not measured."""

    evidence: RobotSimulationEvidence
    runs: dict[str, Any]
    scenario: Any
    circle: Any
    tool_paths: dict[str, Any]
    circle_points: Any
    paper: Any = None


def measure_simulation(
    robot: Any,
    *,
    duration: float = 50.0,
    seed: int = 0,
    progress: Any = None,
    seeds: Any = (),
    workers: int | None = None,
) -> RobotSimulationStudy:
    """ASSC and ASC with the paper's gains and with scaled gains, and CTC, along the paper's circle moved to the
    robot's tool, on the compiled engine; with ``seeds``, also the paper's simulation claims asked of the robot
    (their 50 s scenario and those disturbance seeds, on ``workers`` processes)."""
    from assc_verify.control import make_controller
    from assc_verify.kinematics.references import default_path
    from assc_verify.simulation.run import simulate

    circle = default_path(robot)
    sc = robot_scenario(duration, seed)
    rho = gain_scale(robot, make_controller("assc").gains.K, sc.step)
    variants = {
        "ASSC (paper's gains)": make_controller("assc"),
        "ASC (paper's gains)": make_controller("asc"),
        f"ASSC (x{rho:.3g})": scaled(make_controller("assc"), rho),
        f"ASC (x{rho:.3g})": scaled(make_controller("asc"), rho),
        "CTC": make_controller("ctc"),
    }
    runs = {}
    for label, ctrl in variants.items():
        if progress is not None:
            progress(f"  {robot.name}: {label}, {sc.duration:g} s on the compiled engine (compiled on first use)")
        runs[label] = simulate(ctrl, sc, robot=robot, path=circle)
    out = [Outcome(bool(r.result.diverged), r.metrics.max_error_after_convergence) for r in list(runs.values())[:4]]
    ev = RobotSimulationEvidence(sc.duration, sc.convergence_time, rho, *out)
    from assc_verify.kinematics.fk import CasadiKinematics

    kin = CasadiKinematics(robot.rigid_body, robot.tool_frame)
    after = {k: r for k, r in runs.items() if k.startswith(("ASSC", "ASC"))}
    paths = {
        k: kin.position(robot.angle_map.q_from_phi(r.result.phi[r.result.t >= sc.load_time])) for k, r in after.items()
    }
    p_ref = circle.evaluate(np.linspace(0.0, circle.period, 400))[0]
    paper = None
    if len(seeds):
        from assc_verify.claims import simulation

        if progress is not None:
            progress(f"  {robot.name}: the paper's simulation claims, {len(seeds)} seeded 50 s runs of ASSC and ASC")
        paper = simulation.measure(None, robot, seed=seed, seeds=seeds, workers=workers).evidence
    return RobotSimulationStudy(ev, runs, sc, circle, paths, p_ref, paper)


def simulation_evidence(robot: Any, *, duration: float = 50.0, seed: int = 0) -> RobotSimulationEvidence:
    return measure_simulation(robot, duration=duration, seed=seed).evidence


def _bounded(ev: RobotSimulationEvidence, rules: ClaimRules) -> Judgement:
    """ASSC with the paper's gains does not diverge over the run."""
    return Judgement(CONFIRMED if not ev.assc_paper.diverged else REFUTED)


def _better(assc: str, asc: str) -> Any:
    def judge(ev: RobotSimulationEvidence, rules: ClaimRules) -> Judgement:
        ea, eb = getattr(ev, assc).max_after, getattr(ev, asc).max_after
        better = ea is not None and eb is not None and ea < eb
        return Judgement(CONFIRMED if better else REFUTED, None if ea is None or eb is None else float(eb - ea))

    judge.__doc__ = "ASSC's max error after the convergence time smaller than ASC's (margin in rad)."
    return judge


def simulation_claims(robot: Any) -> tuple[ClaimSpec, ...]:
    s = stem(robot)
    return (
        ClaimSpec(
            f"beyond.{s}.bounded",
            "ASSC keeps the closed loop bounded (with the paper's gains)",
            f"{robot.name}, {robot.n} joints",
            (),
            _bounded,
            "errors",
        ),
        *(
            ClaimSpec(
                f"beyond.{s}.better_than_asc_{tag}",
                "ASSC tracks better than ASC",
                f"{robot.name}, {tag.replace('_', ' ')}",
                (),
                _better(f"assc_{k}", f"asc_{k}"),
                "errors",
            )
            for tag, k in (("paper_gains", "paper"), ("scaled_gains", "scaled"))
        ),
    )


def _on_robot(fn: Any) -> Any:
    def evidence(inputs: Any = None, robot: Any = None, *, seed: int = 0, duration: float = 50.0) -> Any:
        if robot is None:
            from assc_verify.errors import OptionError

            raise OptionError("robot", robot, "the claims beyond the paper need the robot they are judged on")
        return fn(robot, duration=duration, seed=seed)

    return evidence


def simulation_part(robot: Any) -> Part:
    """The simulation claims on ``robot``."""
    return Part(
        "beyond_simulation",
        f"the paper's scenario on {robot.name}",
        simulation_claims(robot),
        _on_robot(simulation_evidence),
        sweepable=False,
    )


# ----------------------------------------------------------------------------- what the report shows besides
def load_with_task(name: str) -> Any:
    """Another robot: loaded by name or URDF path, with the paper's circle moved to its tool (a robot that cannot
    follow one is refused here, with the reason).

    Raises:
        OptionError, UrdfError, StructureError, KinematicsError: an unknown robot, a bad URDF, no circle to follow.
    """
    from assc_verify.kinematics.references import default_path
    from assc_verify.plugins import resolve

    robot = resolve(name)
    default_path(robot)
    return robot


@dataclass(frozen=True)
class RobotTask:
    """The robot's task: the paper's circle moved to its tool, its IK held as a Fourier series.

    Attributes:
        circle: the path (centre [m], radius [m], period [s]).
        task_error: the largest distance of the tool from the circle between the IK's points [m].
        inconsistent_links: the links no rigid body can have (the audit's), used as given.
    """

    circle: Any
    task_error: float
    inconsistent_links: tuple[Any, ...]


def measure_task(robot: Any) -> RobotTask:
    from assc_verify.kinematics.references import default_path, fourier_reference
    from assc_verify.model.audit import inconsistent_links

    circle = default_path(robot)
    ref = fourier_reference(robot, circle)
    return RobotTask(circle, float(ref.task_error), tuple(inconsistent_links(robot.source)))
