"""What several commands check of their inputs before they run."""

from __future__ import annotations

from typing import Any

from assc_verify.cli import format as fmt


def inconsistent_links(source: Any, robot: Any) -> list[Any]:
    """The links of the robot's URDF that no rigid body can have (the audit's test), warned about in one line
    on stderr: the commands run with them as given (documented), and the JSON of ``simulate`` flags them."""
    from assc_verify.model.audit import inconsistent_links as audit

    bad = audit(source)
    fmt.inconsistent_links_warning(bad, robot)
    return bad


def robot_of(args: Any) -> Any:
    """The robot a command runs on: ``--robot`` (or ``--urdf`` where the command has it), else the default robot,
    resolved in one place (:func:`assc_verify.plugins.resolve`: a plug-in's name, an example-robot-data name or a
    URDF path).

    Raises:
        OptionError: both ``--robot`` and ``--urdf``, or an unknown robot.
    """
    from assc_verify.errors import OptionError
    from assc_verify.plugins import resolve

    name, urdf = getattr(args, "robot", None), getattr(args, "urdf", None)
    if name is not None and urdf is not None:
        raise OptionError("robot", name, "give --robot or --urdf, not both")
    return resolve(name if name is not None else urdf)


def is_default(robot: Any) -> bool:
    """Whether ``robot`` is the default robot (the paper's, :data:`assc_verify.plugins.DEFAULT_ROBOT`): the same
    model digest, however it was named."""
    from assc_verify.plugins import default_robot

    return bool(robot.digest == default_robot().digest)


def user_law(spec: str) -> bool:
    """Whether ``--controller`` names a law in a file (``FILE.py:NAME``) rather than a registered one."""
    file, sep, _ = spec.rpartition(":")
    return bool(sep) and file.endswith(".py")


def law_from_spec(spec: str, robot: Any) -> Any:
    """The law ``--controller`` names: a registered one, or a user's ``FILE.py:NAME``, loaded and checked on
    ``robot``, the robot the command runs on."""
    from assc_verify.control import load_controller, make_controller

    return load_controller(spec, robot) if user_law(spec) else make_controller(spec)
