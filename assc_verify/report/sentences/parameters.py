"""The evidence sentences of the parameter claims (:mod:`assc_verify.claims.parameters`)."""

from __future__ import annotations

from assc_verify.claims.parameters import ParameterEvidence
from assc_verify.claims.rules import ClaimRules


def rigid_body(ev: ParameterEvidence, rules: ClaimRules) -> str:
    return (
        f"Pinocchio's joint-torque regressor of the URDF's structure fits the closed form's torques with "
        f"relative residual {ev.regressor_residual:.1e}: the table is a rigid-body model of this structure. "
        f"{ev.rank} of {ev.n_parameters} inertial parameters are identifiable; the table sets 7 of them "
        "(shoulder mx = kappa1, elbow mx = kappa2, shoulder Izz = kappa3, elbow Izz = kappa4, "
        "base Izz = kappa5 - kappa3/2 - kappa4/2, shoulder Iyy = kappa6, elbow Iyy = kappa7) and the rest to 0."
    )


def solid_links(ev: ParameterEvidence, rules: ClaimRules) -> str:
    return (
        f"Over every mass distribution that reproduces the table: {ev.consistency_outcome}; "
        f"{ev.consistency_meaning}. With {ev.gear_ratio:g}:1 gearboxes the table leaves room for at most "
        f"{ev.max_rotor_base:.2g} kg m^2 of rotor inertia at the base motor and "
        f"{max(ev.max_rotor_shoulder or 0.0, ev.max_rotor_elbow or 0.0):.1g} kg m^2 at the shoulder and elbow "
        "motors (reflected inertia N^2 J adds to kappa5, kappa6, kappa7)."
    )


def envelope(ev: ParameterEvidence, rules: ClaimRules) -> str:
    mism = ", ".join(f"kappa{i + 1} {m:+.0%}" for i, m in enumerate(ev.kappa_mismatch))
    return (
        f"Rigid links whose mass lies inside boxes of the Scorbot's size (radius {ev.envelope_radius:g} m, "
        f"{ev.envelope_extension:g} m behind each joint, assumed) "
        f"{'reproduce' if ev.envelope_feasible else 'cannot reproduce'} the table (CasADi/IPOPT over "
        f"point masses, several starts); the closest table misses by {mism}. "
        + (
            f"The smallest envelope that realises it is {ev.smallest_scale:.3g} times larger (radius "
            f"{ev.smallest_radius:.3g} m)."
            if ev.smallest_scale is not None
            else ev.smallest_note
        )
    )


SENTENCES = {"params.rigid_body": rigid_body, "params.solid_links": solid_links, "params.envelope": envelope}
