"""The evidence sentences of the trajectory claims (:mod:`assc_verify.claims.trajectory`)."""

from __future__ import annotations

from assc_verify.claims.rules import ClaimRules
from assc_verify.claims.trajectory import TrajectoryEvidence


def other_branch(ev: TrajectoryEvidence) -> str:
    """What solving the other elbow branch gave."""
    if ev.other_phi2 is not None:
        return f"elbow-down is feasible too (phi2 in [{ev.other_phi2[0]:.3f}, {ev.other_phi2[1]:.3f}] rad)."
    if ev.other_error is None:
        return "none: the arm is not built as the paper's (three revolute joints in series), its IK has no branches."
    return f"elbow-down fails: {ev.other_error}."


def eq19(ev: TrajectoryEvidence, rules: ClaimRules) -> str:
    return (
        "As printed the expression has no time variable (sin(0.04 pi), cos(0.04 pi) are constants): it is "
        "a fixed point, not a trajectory. Read as "
        "P_d(t) = [0.36 + 0.05 sin(0.04 pi t), 0.05 cos(0.04 pi t), 0.4] m: a "
        f"circle of radius 0.05 m at z = 0.4 m with period 50 s, peak speed "
        f"{ev.peak_speed:.4g} m/s (the reading every other row uses)."
    )


def ik(ev: TrajectoryEvidence, rules: ClaimRules) -> str:
    from assc_verify.kinematics.ik import IKOptions

    branch = f"on the elbow-{ev.elbow} branch" if ev.elbow in ("up", "down") else "by the IK nearest the home pose"
    if not ev.within_limits:
        outcome = f"The circle's IK {branch} leaves the joint limits"
    elif not ev.max_fk_residual < 1e-9:
        outcome = f"The IK {branch} misses the circle by more than 1e-9 m"
    else:
        outcome = f"The circle is reachable {branch} inside the joint limits"
    singular = "no singularity" if ev.min_singular_value > IKOptions().sigma_tol else "near a singularity"
    return (
        f"{outcome}: {ev.n_samples} "
        f"samples, max |FK(q) - P_d| = {ev.max_fk_residual:.1e} m (Pinocchio FK), smallest singular value "
        f"of the Jacobian {ev.min_singular_value:.4g} m/rad ({singular}), phi in "
        f"[{', '.join(f'{v:.3f}' for v in ev.phi_min)}] .. [{', '.join(f'{v:.3f}' for v in ev.phi_max)}]"
        f" rad. Other branch: {other_branch(ev)}"
    )


SENTENCES = {"trajectory.eq19_time": eq19, "trajectory.ik": ik}
