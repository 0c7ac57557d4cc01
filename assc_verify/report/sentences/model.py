"""The evidence sentences of the model claims (:mod:`assc_verify.claims.model`)."""

from __future__ import annotations

from assc_verify.claims.core import yes_no
from assc_verify.claims.model import ModelEvidence, coriolis_unbounded, is_eq18
from assc_verify.claims.rules import ClaimRules
from assc_verify.report.common import bound_text, how_certified


def _num(v: float) -> str:
    return f"{v if abs(v) >= 5e-4 else 0.0:.3f}"


def _phi(x: list[float]) -> str:
    return "(" + ", ".join(_num(v) for v in x) + ") rad"


def _model(ev: ModelEvidence) -> str:
    """The closed form the sentences speak of: eq. (18) on the paper's robot, else the robot's own model."""
    return "eq. (18)" if is_eq18(ev) else str(ev.crosscheck.extra.get("model", "the model"))


def eq18(ev: ModelEvidence, rules: ClaimRules) -> str:
    cc = ev.crosscheck
    errs = ", ".join(f"{n} {t.max_rel_err:.1e}" for n, t in cc.terms.items())
    if cc.agree and is_eq18(ev):
        lead = (
            "Eq. (18) with the printed kappas equals the rigid-body dynamics (Pinocchio) of a three-joint "
            "Scorbot-ER URDF with the paper's geometry, whose link inertials are realised from the kappas."
        )
    elif cc.agree:
        lead = (
            f"On this robot the question is asked of its own dynamics model: {_model(ev)} equals the rigid-body "
            "dynamics (Pinocchio) of its URDF."
        )
    else:
        worst = max(cc.terms.values(), key=lambda t: t.max_rel_err)
        lead = (
            f"{_model(ev)[0].upper() + _model(ev)[1:]} differs from the URDF's rigid-body dynamics in "
            f"{', '.join(cc.disagreeing)}; "
            f"worst term {worst.name} at phi = {_phi(worst.worst_phi)}."
        )
    return (
        f"{lead} Largest relative errors over {cc.samples} seeded samples of the joint box "
        f"(seed {cc.seed}): {errs}; tolerance {cc.tolerance.rtol:g} relative."
    )


def spd(ev: ModelEvidence, rules: ClaimRules) -> str:
    cc = ev.crosscheck
    p1 = cc.property1
    return (
        f"max |M - M^T| = {cc.symmetry['paper']:.1e} ({'paper' if is_eq18(ev) else 'model'}), "
        f"{cc.symmetry['urdf']:.1e} (URDF); "
        f"smallest eigenvalue over the samples {cc.min_eigenvalue['paper']:.4g} kg m^2, over the whole "
        f"joint box {p1.m_min.value:.4g} kg m^2 at phi = {_phi(p1.m_min.phi)}."
    )


def property1_M(ev: ModelEvidence, rules: ClaimRules) -> str:
    p1, c = ev.crosscheck.property1, ev.certified
    certified = (
        "Searched, not certified (a found extreme bounds the true one from inside only)."
        if c is None
        else f"Certified over the whole box: lambda_min(M) >= {bound_text(c.m_min.bound, 5, up=False)} "
        f"({how_certified(c.m_min)}) and lambda_max(M) <= {bound_text(c.m_max.bound, 5, up=True)} kg m^2 "
        f"({how_certified(c.m_max)})."
    )
    return (
        f"over the joint box: lambda_min(M) >= m_min = {p1.m_min.value:.5g} kg m^2 "
        f"(attained at phi = {_phi(p1.m_min.phi)}), lambda_max(M) <= m_max = {p1.m_max.value:.5g} kg m^2 "
        f"(at phi = {_phi(p1.m_max.phi)}); "
        + (
            f"grid {p1.grid}x{p1.grid} refined by IPOPT. "
            if p1.grid
            else f"{ev.crosscheck.extra['property1_method']}. "
        )
        + certified
    )


def property1_C(ev: ModelEvidence, rules: ClaimRules) -> str:
    p1, c = ev.crosscheck.property1, ev.certified
    vb = max(p1.velocity_box)
    c_C = None if c is None else c.c_C
    return (
        (
            "As printed (one constant for all states) it fails: C is linear in dphi "
            f"(|C(phi, 2 dphi) - 2 C(phi, dphi)| <= {p1.homogeneity_error:.1e}), so ||C|| grows without bound "
            "with the velocity. "
            if coriolis_unbounded(ev)
            else ""
        )
        + f"What holds is ||C|| <= c_C ||dphi|| with c_C = {p1.c_C.value:.5g} kg m^2 (at phi = "
        f"{_phi(p1.c_C.phi)}); on the velocity box |dq_i| <= {vb:g} rad/s, b_C = {p1.b_C.value:.5g} kg m^2/s "
        f"(at phi = {_phi(p1.b_C.phi)}, dphi = {_phi(p1.b_C.dphi or [0, 0, 0])}/s). "
        + (
            "c_C and b_C are searched, not certified."
            if c_C is None
            else f"Certified over the whole box and the unit sphere of rates: c_C <= "
            f"{bound_text(c_C.bound, 5, up=True)} kg m^2 ({how_certified(c_C)}); b_C is searched, not certified."
        )
    )


def property1_G(ev: ModelEvidence, rules: ClaimRules) -> str:
    p1, c = ev.crosscheck.property1, ev.certified
    certified = (
        "Searched, not certified."
        if c is None
        else f"Certified over the whole box: ||G|| <= {bound_text(c.b_G.bound, 5, up=True)} N m "
        f"({how_certified(c.b_G)})."
    )
    where = " (arm horizontal)" if is_eq18(ev) else ""
    return f"b_G = {p1.b_G.value:.5g} N m, attained at phi = {_phi(p1.b_G.phi)}{where}. " + certified


def property2(ev: ModelEvidence, rules: ClaimRules) -> str:
    sp, su = ev.crosscheck.skew_paper, ev.crosscheck.skew_urdf
    return (
        f"{_model(ev)}: max |N + N^T| = {sp.max_abs:.1e} against |dM/dt| up to {sp.scale:.3g} "
        f"(dM/dt by CasADi AD; finite differences agree to {sp.fd_max_err:.1e}); "
        f"URDF (Pinocchio): {su.max_abs:.1e} (holds: {yes_no(su.holds)}; dM/dt from RNEA derivatives, "
        f"finite differences agree to {su.fd_max_err:.1e})."
        + (
            " A factorisation with the same C dphi that is not the Christoffel one is not skew (figure)."
            if is_eq18(ev)
            else ""
        )
    )


def christoffel(ev: ModelEvidence, rules: ClaimRules) -> str:
    cc = ev.crosscheck
    cp, cu = cc.christoffel_paper, cc.christoffel_urdf
    return (
        f"{_model(ev)}'s C is {'' if cp.holds else 'not '}the Christoffel-symbol matrix of its own M "
        f"(max difference {cp.max_abs_diff:.1e}); Pinocchio's computeCoriolisMatrix for the URDF is "
        f"{'' if cu.holds else 'not '}the Christoffel matrix of the URDF's M ({cu.max_abs_diff:.1e}), "
        f"and the two agree (term C, {cc.terms['C'].max_rel_err:.1e} relative)."
    )


def potential(ev: ModelEvidence, rules: ClaimRules) -> str:
    gr = ev.crosscheck.gravity
    return (
        f"dG/dphi is symmetric (max asymmetry {gr.curl_max:.1e}) and closed-loop integrals of G . dphi "
        f"vanish (max {gr.loop_integral_max:.1e} J), so G is the gradient of a potential; it is the "
        f"gradient of the URDF's potential energy: {yes_no(gr.matches_urdf_potential)} "
        f"(max error {gr.potential_max_err:.1e} J)."
    )


SENTENCES = {
    "model.eq18_rigid_body": eq18,
    "model.M_spd": spd,
    "model.property1_M": property1_M,
    "model.property1_C": property1_C,
    "model.property1_G": property1_G,
    "model.property2": property2,
    "model.C_christoffel": christoffel,
    "model.G_potential": potential,
}
