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
