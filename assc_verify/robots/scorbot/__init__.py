"""The paper's robot, the Scorbot-ER, as a plug-in: everything specific to it, in one package.

======================  ===========================================================================
module                  what it holds
======================  ===========================================================================
``robot``               :func:`scorbot` (the robot assembled: its URDF, eq. 18, its angle map, its task),
                        :func:`is_library_urdf`, :func:`paper_params`
``plugin``              the robot plug-in (``PLUGIN``, the entry point ``scorbot`` of ``assc_verify.robots``)
``angles``              the map phi = T q between the paper's absolute angles and the URDF's joint angles
``params``              the parameter table (eq. 18, Sec. 3), the joint limits, the realisation's choices
``closed_form``         eq. (18) as printed: M, C, G, F and their symbolic form with its derivatives
``dynamics``            eq. (18) as a :class:`~assc_verify.dynamics.DynamicsModel` (with the sine-cosine
                        identities that make the compiled engine fast)
``realisation``         the parameter table realised as link masses, centres and inertias
``urdf``                its URDF generated from the table (``urdf/scorbot_er.urdf``), found and loaded
``ik``                  the closed-form IK of the wrist point (NumPy and CasADi)
``reference``           the paper's circle (eq. 19) through that IK, the robot's joint reference
``eq18_check``          eq. (18) as the closed-form side of the cross-check (:class:`Eq18Model`), and
                        Property 2 along a path
``bounds``              Property 1's constants of eq. (18) by grid and IPOPT; M's eigenvalue landscape
``identify``            the regressor fit of eq. (18) to the URDF's structure; its identifiable combinations
``validate``            can the kappas be realised by physical links? (consistency, rotor inertias)
``envelope``            can links inside boxes of the Scorbot's size reproduce the kappas?
======================  ===========================================================================

The names below are imported from their modules on first use (the modules import each other's layers, so
nothing is loaded here eagerly).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "scorbot": "robot",
    "is_library_urdf": "robot",
    "PLUGIN": "plugin",
    "paper_params": "robot",
    "SCORBOT_ANGLE_MAP": "angles",
    "PaperDynamics": "dynamics",
    "PaperParameters": "params",
    "JointLimits": "params",
    "RealisationChoices": "params",
    "ScorbotClosedFormIK": "ik",
    "load_scorbot": "urdf",
    "scorbot_urdf_xml": "urdf",
    "CircleIK": "reference",
    "Eq18Model": "eq18_check",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
