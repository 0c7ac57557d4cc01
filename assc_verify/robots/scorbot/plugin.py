"""The paper's Scorbot-ER as a robot plug-in (entry point ``scorbot`` of the group ``assc_verify.robots``, registered
by the library's own ``pyproject.toml``): :func:`~assc_verify.robots.scorbot.robot.scorbot`, and the library's URDF
as its own file however it is named."""

from __future__ import annotations

from pathlib import Path

from assc_verify.robot import Robot, RobotPlugin


def _build() -> Robot:
    from assc_verify.robots.scorbot.robot import scorbot

    return scorbot()


def _owns(path: Path) -> bool:
    from assc_verify.robots.scorbot.robot import is_library_urdf

    return is_library_urdf(path)


PLUGIN = RobotPlugin(
    "scorbot",
    _build,
    "the paper's Scorbot-ER: 3 joints, eq. (18) in its absolute angles, the circle of eq. (19)",
    owns=_owns,
)
