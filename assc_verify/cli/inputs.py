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


def user_law(spec: str) -> bool:
    """Whether ``--controller`` names a law in a file (``FILE.py:NAME``) rather than a registered one."""
    file, sep, _ = spec.rpartition(":")
    return bool(sep) and file.endswith(".py")


def law_from_spec(spec: str, robot: Any) -> Any:
    """The law ``--controller`` names: a registered one, or a user's ``FILE.py:NAME``, loaded and checked on
    ``robot``, the robot the command runs on."""
    from assc_verify.control import load_controller, make_controller

    return load_controller(spec, robot) if user_law(spec) else make_controller(spec)
