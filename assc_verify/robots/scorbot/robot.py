"""The paper's robot: the Scorbot-ER, its closed form (eq. 18), its angle map and its URDF, in one place.

* the closed form: :mod:`assc_verify.robots.scorbot.closed_form` (behind the common
  interface as :class:`assc_verify.robots.scorbot.dynamics.PaperDynamics`);
* the angle map phi = T q: :data:`assc_verify.robots.scorbot.angles.SCORBOT_ANGLE_MAP`;
* the URDF generated from the paper's table: :mod:`assc_verify.robots.scorbot.urdf`
  (``urdf/scorbot_er.urdf``);
* the parameter table: :class:`assc_verify.robots.scorbot.params.PaperParameters`.

:func:`scorbot` gathers them into a :class:`assc_verify.robot.Robot`; the plug-in
(:mod:`assc_verify.robots.scorbot.plugin`) registers it as ``scorbot`` and owns the library's URDF
(:func:`is_library_urdf`).
"""

from __future__ import annotations

import functools
import os

import numpy as np

from assc_verify.robot import Robot, load_robot
from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP
from assc_verify.robots.scorbot.dynamics import PaperDynamics
from assc_verify.robots.scorbot.params import PaperParameters


def scorbot(path: str | os.PathLike[str] | None = None, params: PaperParameters | None = None) -> Robot:
    """The Scorbot-ER as a :class:`Robot`: the library's URDF (or ``path``), eq. (18) in the paper's angles.

    On the library's URDF the value is built once per process and parameter table and shared (the URDF
    is read once however many runs, figures and checks use it); treat it as read-only.

    Raises:
        UrdfError: bad file.
        StructureError: not three revolute joints in series.
    """
    if path is None:
        if params is not None and not isinstance(params, PaperParameters):
            from assc_verify.errors import ArgumentTypeError

            raise ArgumentTypeError("params", params, "PaperParameters (or None for the paper's)")
        return _library_scorbot(params or PaperParameters())
    return _build(path, params)


@functools.lru_cache(maxsize=16)
def _library_scorbot(params: PaperParameters) -> Robot:
    return _build(None, params)


def paper_params(robot: Robot, params: PaperParameters | None = None) -> PaperParameters:
    """``params``, else the eq. (18) table of the robot's model (the paper's table for another model)."""
    if params is not None:
        return params
    return robot.dynamics.params if isinstance(robot.dynamics, PaperDynamics) else PaperParameters()


def _build(path: str | os.PathLike[str] | None, params: PaperParameters | None) -> Robot:
    import dataclasses

    from assc_verify.robots.scorbot.ik import ScorbotClosedFormIK
    from assc_verify.robots.scorbot.reference import paper_circle
    from assc_verify.robots.scorbot.urdf import default_urdf_path

    p = params or PaperParameters()
    robot = load_robot(
        path if path is not None else default_urdf_path(),
        angle_map=SCORBOT_ANGLE_MAP,
        dynamics=PaperDynamics(p),
        gravity=p.g,
    )
    robot.rigid_body.require_paper_structure()
    # home: the start of eq. (19)'s circle on the elbow-up branch (docs/assumptions.md, "Trajectory")
    start = paper_circle().evaluate(np.zeros(1))[0][0]
    return dataclasses.replace(
        robot,
        home=ScorbotClosedFormIK(p).solve(start, "up"),
        task=paper_circle(),
        reference=functools.partial(_closed_form_reference, p),
        reach=ScorbotClosedFormIK(p),
    )


def _closed_form_reference(params: PaperParameters, path: object, elbow: str) -> object:
    """A circle's joint reference through the closed-form IK (:class:`CircleIK`), None for another path."""
    from assc_verify.kinematics.paths import CirclePath
    from assc_verify.robots.scorbot.reference import CircleIK

    return CircleIK(path, params, elbow) if isinstance(path, CirclePath) else None


def is_library_urdf(robot: str | os.PathLike[str]) -> bool:
    """Whether a robot name or URDF path names the library's own Scorbot-ER URDF (the same file, or a file with
    the same text as the generator writes): such a robot is the paper's robot, however it is named, and runs
    as :func:`scorbot` does (eq. 18 along eq. 19), not as a generic URDF (the plug-in's ``owns``).

    Raises:
        OptionError: neither a URDF file nor a known robot name.
    """
    from pathlib import Path

    from assc_verify.files import read_user_text
    from assc_verify.robot import resolve_urdf
    from assc_verify.robots.scorbot.urdf import default_urdf_path, scorbot_urdf_xml

    _, path = resolve_urdf(robot)
    if Path(path).resolve() == Path(default_urdf_path()).resolve():
        return True
    try:
        return read_user_text(path, "robot") == scorbot_urdf_xml()
    except Exception:  # noqa: BLE001 - an unreadable file is not the library's; loading it says why
        return False


__all__ = [
    "scorbot",
    "is_library_urdf",
    "paper_params",
    "PaperDynamics",
    "SCORBOT_ANGLE_MAP",
]
