"""The composition root: which robots exist, and the one place a robot's name becomes a
:class:`~assc_verify.robot.Robot`.

A robot plug-in is a Python distribution that registers a :class:`~assc_verify.robot.RobotPlugin` (or a function
returning a :class:`~assc_verify.robot.Robot`) under the entry-point group ``assc_verify.robots``, in its
``pyproject.toml``::

    [project.entry-points."assc_verify.robots"]
    two_link = "my_robot:plugin"

The library registers the paper's Scorbot-ER the same way (``scorbot``, in its own ``pyproject.toml``).  A plug-in
is found, not imported by name: :func:`installed` lists the entry points of the environment, and a plug-in's module
is imported only when its robot is asked for.

:func:`resolve` takes what a user types: a plug-in's name, an example-robot-data name (``ur5``, ``panda``, ...) or
a URDF path (a plug-in that owns that file, as the Scorbot plug-in owns the library's URDF, builds it).  The
default robot, :data:`DEFAULT_ROBOT`, is chosen here and nowhere below: the command line, the report and the pytest
plugin take it from :func:`default_robot`; every numerical function takes the robot it runs on.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from assc_verify.errors import OptionError, UserModelError
from assc_verify.robot import Robot, RobotPlugin, load_robot, resolve_urdf

GROUP = "assc_verify.robots"
"""The entry-point group of robot plug-ins."""

DEFAULT_ROBOT = "scorbot"
"""The robot the command line, the report and the pytest plugin take when none is named: the paper's."""


@dataclass(frozen=True)
class Installed:
    """A robot plug-in found in the environment (not yet imported).

    Attributes:
        name: the entry point's name (the robot's name).
        target: ``module:attribute`` it points at.
        distribution: the distribution that registers it, with its version.
    """

    name: str
    target: str
    distribution: str


@functools.lru_cache(maxsize=1)
def _entry_points() -> tuple[metadata.EntryPoint, ...]:
    return tuple(sorted(metadata.entry_points(group=GROUP), key=lambda e: e.name))


def installed() -> tuple[Installed, ...]:
    """Every robot plug-in registered in this environment, by name.

    Raises:
        OptionError: two distributions register the same name (which one is meant cannot be told).
    """
    seen: dict[str, Installed] = {}
    for ep in _entry_points():
        dist = ep.dist
        label = f"{dist.metadata['Name']} {dist.version}" if dist is not None else "?"
        found = Installed(ep.name, ep.value, label)
        if ep.name in seen and seen[ep.name].target != found.target:
            raise OptionError(
                "robot plug-in",
                ep.name,
                f"is registered twice, by {seen[ep.name].distribution} ({seen[ep.name].target}) and by {label} "
                f"({ep.value}); uninstall one",
            )
        seen[ep.name] = found
    return tuple(seen.values())


def plugin(name: str) -> RobotPlugin:
    """The plug-in registered as ``name``, imported.

    Raises:
        OptionError: no plug-in of that name (the installed ones are listed), or two distributions register it.
        UserModelError: its module does not import, or its object is neither a RobotPlugin nor a function.
    """
    found = {ep.value: ep for ep in _entry_points() if ep.name == name}
    if len(found) > 1:
        installed()  # names both distributions
    for ep in found.values():
        return _load(ep)
    names = ", ".join(p.name for p in installed()) or "none"
    raise OptionError("robot", name, f"no robot plug-in of that name (installed: {names})")


@functools.cache
def _load(ep: metadata.EntryPoint) -> RobotPlugin:
    from assc_verify.dynamics.user import user_failure

    spec = f"{ep.name} ({ep.value})"
    try:
        obj = ep.load()
    except BaseException as exc:  # a plug-in's own failure, named with it (a real Ctrl-C passes as itself)
        raise user_failure(spec, "importing it", exc, "robot plug-in") from exc
    if isinstance(obj, RobotPlugin):
        if obj.name != ep.name:
            raise UserModelError(
                spec, f"its RobotPlugin is named {obj.name!r}; the entry point's name must be the same", "robot plug-in"
            )
        return obj
    if callable(obj):
        return RobotPlugin(ep.name, obj)
    raise UserModelError(
        spec, f"is a {type(obj).__name__}; expected a RobotPlugin or a function returning a Robot", "robot plug-in"
    )


def build(p: RobotPlugin) -> Robot:
    """The plug-in's robot, checked to be a :class:`Robot`.

    Raises:
        UserModelError: its ``build`` fails or returns something else.
    """
    from assc_verify.dynamics.user import user_failure

    spec = p.name
    try:
        robot = p.build()
    except BaseException as exc:  # the plug-in's failure, named with it (an AsscError passes as itself)
        from assc_verify.errors import AsscError

        if isinstance(exc, AsscError):
            raise
        raise user_failure(spec, "building its robot", exc, "robot plug-in") from exc
    if not isinstance(robot, Robot):
        raise UserModelError(spec, f"build() returned a {type(robot).__name__}, not a Robot", "robot plug-in")
    return robot


def resolve(robot: str | os.PathLike[str] | Robot | None = None) -> Robot:
    """A robot from what a user gives: a :class:`Robot` as it is; None the default (:data:`DEFAULT_ROBOT`); a
    plug-in's name its robot; a URDF path that a plug-in owns that plug-in's robot; else
    :func:`~assc_verify.robot.load_robot` of the example-robot-data name or URDF file.

    Raises:
        OptionError: neither a plug-in, nor a known robot name, nor a URDF file.
        UrdfError, StructureError: a bad file.
        UserModelError: a plug-in that fails.
    """
    if isinstance(robot, Robot):
        return robot
    if robot is None:
        return build(plugin(DEFAULT_ROBOT))
    if not isinstance(robot, (str, os.PathLike)):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError("robot", robot, "a robot plug-in's name, an example-robot-data name or a URDF path")
    text = os.fspath(robot)
    names = {p.name for p in installed()}
    if text in names:
        return build(plugin(text))
    try:
        _, path = resolve_urdf(text)
    except OptionError as exc:
        if text.endswith(".urdf") or os.sep in text:
            raise  # a file that is not there
        raise OptionError(
            "robot", text, f"is no robot plug-in ({', '.join(sorted(names)) or 'none installed'}) and {exc.reason}"
        ) from None
    for name in sorted(names):
        p = plugin(name)
        if p.owns is not None and p.owns(Path(path)):
            return build(p)
    return load_robot(text)


def resolve_with_task(robot: str | os.PathLike[str] | Robot) -> Robot:
    """:func:`resolve`, refusing a robot that has no task to follow (the report's parts run along it): its own
    (:attr:`Robot.task`) or the paper's circle moved to its tool, with the reason it cannot.

    Raises:
        OptionError, UrdfError, StructureError, KinematicsError: an unknown robot, a bad URDF, no circle to follow.
    """
    from assc_verify.kinematics.references import default_path

    found = resolve(robot)
    default_path(found)
    return found


def default_robot() -> Robot:
    """The default robot, :data:`DEFAULT_ROBOT` (the paper's Scorbot-ER)."""
    return resolve(None)


def robot_plugin(robot: Robot) -> RobotPlugin | None:
    """The plug-in that builds ``robot`` (a robot of its name, or of a file it owns, with the same model digest as
    its own), or None for a bare URDF's (the same file loaded by :func:`~assc_verify.robot.load_robot` under its own
    name is not the plug-in's robot: the plug-in's claims are about its robot, not about any model of that file)."""
    for found in installed():
        try:
            p = plugin(found.name)
        except Exception:  # noqa: BLE001 - a plug-in that fails to load owns no robot; `robots` says why
            continue
        named = robot.name == p.name or (p.owns is not None and p.owns(Path(robot.source)))
        if not named:
            continue
        try:
            if build(p).digest == robot.digest:
                return p
        except Exception:  # noqa: BLE001 - a plug-in that fails to build owns no robot; `robots` says why
            continue
    return None


def plugin_parts(robot: Robot) -> tuple[Any, ...]:
    """The claims the robot's plug-in brings (its ``parts()``, each an ``assc_verify.claims.Part``, which
    :func:`assc_verify.claims.register_part` checks), or none for a robot no plug-in builds.

    Raises:
        UserModelError: ``parts()`` fails.
    """
    from assc_verify.dynamics.user import user_failure

    p = robot_plugin(robot)
    if p is None or p.parts is None:
        return ()
    spec = p.name
    try:
        parts = tuple(p.parts())
    except BaseException as exc:  # the plug-in's failure, named with it (a real Ctrl-C passes as itself)
        raise user_failure(spec, "listing its parts", exc, "robot plug-in") from exc
    return parts


def describe() -> list[dict[str, Any]]:
    """What ``assc-verify robots`` lists: each plug-in's name, distribution, target and description, with its
    robot's joints (or why it does not build)."""
    from assc_verify.errors import AsscError

    rows = []
    for found in installed():
        row: dict[str, Any] = {"name": found.name, "distribution": found.distribution, "target": found.target}
        try:
            p = plugin(found.name)
            row["description"] = p.description
            robot = build(p)
            row.update(joints=robot.n, joint_names=list(robot.joint_names), dynamics=robot.dynamics.name)
            row["digest"] = robot.digest
        except AsscError as exc:
            row["error"] = str(exc)
        rows.append(row)
    return rows


__all__ = [
    "GROUP",
    "DEFAULT_ROBOT",
    "Installed",
    "installed",
    "plugin",
    "build",
    "resolve",
    "default_robot",
    "robot_plugin",
    "plugin_parts",
    "describe",
]
