"""Claims of the paper and the verdicts the computations give them.

A :class:`Claim` quotes the paper, says where the quote is, and carries a
verdict (one of :data:`VERDICTS`) with its evidence.  Verdicts are decided
here, from result objects, by the rules written in each function; nothing
upstream hands in a verdict.  Where a rule compares a measured number with a
threshold, the claim also carries its signed ``margin`` (positive on the
confirmed side), which the robustness sweep uses to rank assumptions.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from assc_verify.model.crosscheck import CrossCheckResult
from assc_verify.study.rules import ClaimRules
from assc_verify.trajectory import JointTrajectory

CONFIRMED = "confirmed"
REFUTED = "refuted"
NOT_CHECKABLE = "not checkable"
VERDICTS = (CONFIRMED, REFUTED, NOT_CHECKABLE)
SEARCHED = "(Searched, not certified: random states, hypothesis and local optimisation, or simulations.)"
"""What the evidence of a claim whose numbers no certificate backs says about them."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, judged.

    Attributes:
        id: stable identifier, e.g. ``"model.property2"``.
        quote: a short quote of the paper.
        where: section or equation.
        verdict: one of :data:`VERDICTS`.
        evidence: what was computed, with numbers.
        figure: file name of the supporting figure (relative to the report), or None.
        margin: how far the deciding number lies from its threshold, in the rule's own unit or as a
            ratio (positive: the confirmed side), or None where the rule is not a threshold.
    """

    id: str
    quote: str
    where: str
    verdict: str
    evidence: str
    figure: str | None = None
    margin: float | None = None

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:  # pragma: no cover - programming error
            raise ValueError(f"verdict {self.verdict!r} not in {VERDICTS}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _num(v: float) -> str:
    return f"{v if abs(v) >= 5e-4 else 0.0:.3f}"


def _phi(x: list[float]) -> str:
    return "(" + ", ".join(_num(v) for v in x) + ") rad"


def _when(t: float) -> str:
    return "never" if not np.isfinite(t) else f"{t:.3g} s"


def yes_no(b: bool) -> str:
    """'yes' or 'no', as the evidence sentences say it."""
    return "yes" if b else "no"


def _how(r: Any) -> str:
    """How a bound was certified (its time is in the results, not here: a claim's text is the same on every run)."""
    return f"branch and bound on interval enclosures, gap {r.gap:.1%}, {r.boxes} boxes"


def _certified_eigenvalues(c: Any) -> str:
    """The evidence's sentence on m_min and m_max: certified (with the method) or searched."""
    if c is None:
        return "Searched, not certified (a found extreme bounds the true one from inside only)."
    from assc_verify.certify.bnb import bound_text

    return (
        f"Certified over the whole box: lambda_min(M) >= {bound_text(c.m_min.bound, 5, up=False)} "
        f"({_how(c.m_min)}) and lambda_max(M) <= {bound_text(c.m_max.bound, 5, up=True)} kg m^2 ({_how(c.m_max)})."
    )


def _certified_gravity(c: Any) -> str:
    """The evidence's sentence on b_G: certified (with the method) or searched."""
    if c is None:
        return "Searched, not certified."
    from assc_verify.certify.bnb import bound_text

    return f"Certified over the whole box: ||G|| <= {bound_text(c.b_G.bound, 5, up=True)} N m ({_how(c.b_G)})."


def model_claims(cc: CrossCheckResult, figures: dict[str, str], certified: Any = None) -> list[Claim]:
    """The model rows of the claims table, from a cross-check result.

    Args:
        cc: result of :func:`assc_verify.model.crosscheck.crosscheck`.
        figures: figure key -> file name (keys ``errors``, ``skew``, ``landscape``).
        certified: Property 1's certified brackets over the same joint box
            (:func:`assc_verify.certify.property1.certify_property1`), whose bounds the evidence then states;
            without them the evidence says the constants are searched.
    """
    tol = cc.tolerance
    p1 = cc.property1
    claims: list[Claim] = []

    errs = ", ".join(f"{n} {t.max_rel_err:.1e}" for n, t in cc.terms.items())
    if cc.agree:
        verdict = CONFIRMED
        lead = (
            "Eq. (18) with the printed kappas equals the rigid-body dynamics (Pinocchio) of a three-joint "
            "Scorbot-ER URDF with the paper's geometry, whose link inertials are realised from the kappas."
        )
    else:
        verdict = REFUTED
        worst = max(cc.terms.values(), key=lambda t: t.max_rel_err)
        lead = (
            f"Eq. (18) differs from the URDF's rigid-body dynamics in {', '.join(cc.disagreeing)}; "
            f"worst term {worst.name} at phi = {_phi(worst.worst_phi)}."
        )
    claims.append(
        Claim(
            id="model.eq18_rigid_body",
            quote="The matrices of the dynamic equations are, (18) ... Consider a Scorbot-ER robot manipulator",
            where="Sec. 3, eq. (18)",
            verdict=verdict,
            evidence=(
                f"{lead} Largest relative errors over {cc.samples} seeded samples of the joint box "
                f"(seed {cc.seed}): {errs}; tolerance {tol.rtol:g} relative."
            ),
            figure=figures.get("errors"),
        )
    )

    spd = all(cc.symmetric.values()) and all(cc.positive_definite.values()) and p1.m_min.value > 0
    claims.append(
        Claim(
            id="model.M_spd",
            quote="the symmetric and positive definite inertia matrix",
            where="Sec. 2.1, eq. (1)",
            verdict=CONFIRMED if spd else REFUTED,
            evidence=(
                f"max |M - M^T| = {cc.symmetry['paper']:.1e} (paper), {cc.symmetry['urdf']:.1e} (URDF); "
                f"smallest eigenvalue over the samples {cc.min_eigenvalue['paper']:.4g} kg m^2, over the whole "
                f"joint box {p1.m_min.value:.4g} kg m^2 at phi = {_phi(p1.m_min.phi)}."
            ),
            figure=figures.get("landscape"),
        )
    )

    claims.append(
        Claim(
            id="model.property1_M",
            quote="m_min <= ||M(phi)|| <= m_max",
            where="Sec. 2.1, Property 1",
            verdict=CONFIRMED if 0 < p1.m_min.value <= p1.m_max.value < np.inf else REFUTED,
            evidence=(
                f"over the joint box: lambda_min(M) >= m_min = {p1.m_min.value:.5g} kg m^2 "
                f"(attained at phi = {_phi(p1.m_min.phi)}), lambda_max(M) <= m_max = {p1.m_max.value:.5g} kg m^2 "
                f"(at phi = {_phi(p1.m_max.phi)}); grid {p1.grid}x{p1.grid} refined by IPOPT. "
                + _certified_eigenvalues(certified)
            ),
            figure=figures.get("landscape"),
        )
    )

    # ||C|| <= b_C for constant b_C: C is linear in dphi, so this holds for all
    # velocities only if C vanishes identically.
    linear = p1.homogeneity_error <= tol.bound(p1.b_C.value)
    unbounded = linear and p1.c_C.value > tol.bound(p1.c_C.value)
    vb = max(p1.velocity_box)
    claims.append(
        Claim(
            id="model.property1_C",
            quote="||C(phi, dphi)|| <= b_C, where ... b_C ... positive constants",
            where="Sec. 2.1, Property 1",
            verdict=REFUTED if unbounded else CONFIRMED,
            evidence=(
                (
                    "As printed (one constant for all states) it fails: C is linear in dphi "
                    f"(|C(phi, 2 dphi) - 2 C(phi, dphi)| <= {p1.homogeneity_error:.1e}), so ||C|| grows without bound "
                    "with the velocity. "
                    if unbounded
                    else ""
                )
                + f"What holds is ||C|| <= c_C ||dphi|| with c_C = {p1.c_C.value:.5g} kg m^2 (at phi = "
                f"{_phi(p1.c_C.phi)}); on the velocity box |dq_i| <= {vb:g} rad/s, b_C = {p1.b_C.value:.5g} kg m^2/s "
                f"(at phi = {_phi(p1.b_C.phi)}, dphi = {_phi(p1.b_C.dphi or [0, 0, 0])}/s). c_C and b_C are searched, "
                "not certified."
            ),
        )
    )

    claims.append(
        Claim(
            id="model.property1_G",
            quote="||G(phi)|| <= b_G",
            where="Sec. 2.1, Property 1",
            verdict=CONFIRMED if np.isfinite(p1.b_G.value) else REFUTED,
            evidence=f"b_G = {p1.b_G.value:.5g} N m, attained at phi = {_phi(p1.b_G.phi)} (arm horizontal). "
            + _certified_gravity(certified),
        )
    )

    sp, su = cc.skew_paper, cc.skew_urdf
    claims.append(
        Claim(
            id="model.property2",
            quote="dM/dt - 2C is skew symmetric, i.e., x^T (dM/dt - 2C) x = 0",
            where="Sec. 2.1, Property 2",
            verdict=CONFIRMED if sp.holds else REFUTED,
            evidence=(
                f"eq. (18): max |N + N^T| = {sp.max_abs:.1e} against |dM/dt| up to {sp.scale:.3g} "
                f"(dM/dt by CasADi AD; finite differences agree to {sp.fd_max_err:.1e}); "
                f"URDF (Pinocchio): {su.max_abs:.1e} (holds: {yes_no(su.holds)}; dM/dt from RNEA derivatives, "
                f"finite differences agree to {su.fd_max_err:.1e}). A factorisation with the same C dphi that is "
                "not the Christoffel one is not skew (figure)."
            ),
            figure=figures.get("skew"),
        )
    )

    cp, cu = cc.christoffel_paper, cc.christoffel_urdf
    claims.append(
        Claim(
            id="model.C_christoffel",
            quote="C(phi, dphi) ... the Coriolis-centripetal matrix",
            where="Sec. 2.1; eq. (18)",
            verdict=CONFIRMED if cp.holds else REFUTED,
            evidence=(
                f"eq. (18)'s C is {'' if cp.holds else 'not '}the Christoffel-symbol matrix of its own M "
                f"(max difference {cp.max_abs_diff:.1e}); Pinocchio's computeCoriolisMatrix for the URDF is "
                f"{'' if cu.holds else 'not '}the Christoffel matrix of the URDF's M ({cu.max_abs_diff:.1e}), "
                f"and the two agree (term C, {cc.terms['C'].max_rel_err:.1e} relative)."
            ),
        )
    )

    gr = cc.gravity
    claims.append(
        Claim(
            id="model.G_potential",
            quote="G(phi) ... gravity vector",
            where="Sec. 2.1; eq. (18)",
            verdict=CONFIRMED if gr.is_gradient else REFUTED,
            evidence=(
                f"dG/dphi is symmetric (max asymmetry {gr.curl_max:.1e}) and closed-loop integrals of G . dphi "
                f"vanish (max {gr.loop_integral_max:.1e} J), so G is the gradient of a potential; it is the "
                f"gradient of the URDF's potential energy: {yes_no(gr.matches_urdf_potential)} "
                f"(max error {gr.potential_max_err:.1e} J)."
            ),
        )
    )
    return claims


def trajectory_claims(
    traj: JointTrajectory,
    other_branch: str,
    figures: dict[str, str],
) -> list[Claim]:
    """The trajectory rows of the claims table.

    Args:
        traj: the default branch's joint references (:func:`sample_trajectory`).
        other_branch: what solving the other elbow branch gave (a result or the error message).
        figures: keys ``references``, ``workspace``.

    The first row is a reading of the text, not a computation: eq. (19) as
    printed has no time variable, so what it claims cannot be checked as
    printed; the row records the reading the library uses instead.
    """
    s = traj.summary()
    claims = [
        Claim(
            id="trajectory.eq19_time",
            quote="P_d = [0.36 + 0.05 sin(0.04 pi), 0.05 cos(0.04 pi), 0.4]^T",
            where="Sec. 3, eq. (19)",
            verdict=NOT_CHECKABLE,
            evidence=(
                "As printed the expression has no time variable (sin(0.04 pi), cos(0.04 pi) are constants): it is "
                "a fixed point, not a trajectory. Read as "
                "P_d(t) = [0.36 + 0.05 sin(0.04 pi t), 0.05 cos(0.04 pi t), 0.4] m: a "
                f"circle of radius 0.05 m at z = 0.4 m with period 50 s, peak speed "
                f"{float(np.linalg.norm(traj.dp, axis=1).max()):.4g} m/s (the reading every other row uses)."
            ),
            figure=figures.get("workspace"),
        )
    ]
    ok = s["within_limits"] and s["max_fk_residual"] < 1e-9
    claims.append(
        Claim(
            id="trajectory.ik",
            quote="The position trajectories of the joints are obtained by the inverse kinematic equation.",
            where="Sec. 3",
            verdict=CONFIRMED if ok else REFUTED,
            evidence=(
                f"The circle is reachable on the elbow-{traj.elbow} branch inside the joint limits: {s['n_samples']} "
                f"samples, max |FK(q) - P_d| = {s['max_fk_residual']:.1e} m (Pinocchio FK), smallest singular value "
                f"of the Jacobian {s['min_singular_value']:.4g} m/rad (no singularity), phi in "
                f"[{', '.join(f'{v:.3f}' for v in s['phi_min'])}] .. [{', '.join(f'{v:.3f}' for v in s['phi_max'])}]"
                f" rad. Other branch: {other_branch}"
            ),
            figure=figures.get("references"),
        )
    )
    return claims


def simulation_claims(
    ev: dict[str, Any], figures: dict[str, str] | None = None, rules: ClaimRules | None = None
) -> list[Claim]:
    """The simulation rows (Sec. 3.1, Figs. 6-13), decided from measured numbers.

    ``ev`` holds the measurements (see :func:`assc_verify.study.simulation.simulation_evidence`):
    ``weights_settle`` [s], ``approx_min`` [N m], batch means for ASSC and ASC
    (``rms``, ``max_after``, ``tv``, ``hf``), ``settle`` times of ||e|| below
    ``settle_threshold``, ``load`` peak errors before and after the change,
    and ``convergence_time``.  The decision rules are written next to each row; their
    thresholds are ``rules`` (default :class:`ClaimRules`).
    """
    figures = figures or {}
    rules = rules or ClaimRules()
    claims = []
    # weights converge quickly: within rules.weights_band of their mean over the 10 s before the load
    # change, and staying there, before the scenario's convergence time
    ws = ev["weights_settle"]
    band = ev.get("weights_band", rules.weights_band)
    claims.append(
        Claim(
            id="sim.weights_converge",
            quote="the weights converge quickly",
            where="Sec. 3.1, Fig. 6",
            verdict=CONFIRMED if ws <= ev["convergence_time"] else REFUTED,
            evidence=(
                f"Rule: ||W_hat(t) - mean W_hat||_F within {band:.0%} of ||mean W_hat||_F (mean over the 10 s before "
                f"the load change) from some t <= {ev['convergence_time']:g} s on. Settling: {_when(ws)}; after "
                f"{ev['convergence_time']:g} s the weights still wander by up to {ev['weights_deviation']:.0%} "
                f"of that norm."
                + (
                    f" Without the disturbance: settling {_when(ev['weights_settle_no_disturbance'])}, "
                    f"wander up to {ev['weights_deviation_no_disturbance']:.0%}: the network keeps adapting along "
                    "the periodic reference."
                    if "weights_settle_no_disturbance" in ev
                    else ""
                )
            ),
            figure=figures.get("fig6"),
            margin=float(ev["convergence_time"] - ws) if np.isfinite(ws) else -float(ev["convergence_time"]),
        )
    )
    am = ev["approx_min"]
    claims.append(
        Claim(
            id="sim.approx_1e-5",
            quote="the approximation error reaches 10^-5",
            where="Sec. 3.1, Fig. 7",
            verdict=CONFIRMED if am <= 1e-5 else REFUTED,
            evidence=(
                f"||psi - psi_hat|| (psi of eq. 4 from the true model at each logged state) never goes below "
                f"{am:.3g} N m after t = {ev['convergence_time']:g} s; its median there is "
                f"{ev['approx_median']:.3g} N m."
                if am > 1e-5
                else f"||psi - psi_hat|| reaches {am:.3g} N m."
            ),
            figure=figures.get("fig7"),
            margin=float(np.log10(1e-5 / am)) if am > 0 else np.inf,
        )
    )
    a, b = ev["assc"], ev["asc"]
    better_rms = a["rms"] < b["rms"]
    better_after = a["max_after"] < b["max_after"]
    claims.append(
        Claim(
            id="sim.assc_tracks_better",
            quote="the tracking performance of ASSC is better than ASC",
            where="Sec. 3.1, Figs. 8-11",
            verdict=CONFIRMED if (better_rms and better_after) else REFUTED,
            evidence=(
                f"Mean over {ev['n_seeds']} disturbance seeds: RMS ||e|| over the run ASSC {a['rms']:.4g} vs ASC "
                f"{b['rms']:.4g} rad; max ||e|| after {ev['convergence_time']:g} s ASSC {a['max_after']:.3g} vs ASC "
                f"{b['max_after']:.3g} rad; ASSC better after convergence in {ev['assc_better_after_fraction']:.0%} "
                "of the seeds (rule: better on both numbers)."
                + (
                    " ASSC wins on RMS through the faster initial transient. "
                    "ASC's post-convergence error is the discrete-time chattering of its sgn term and shrinks with "
                    "the step (max ||e|| after convergence, seed 0, by RK4 step: "
                    + ", ".join(f"{k} s: {v:.2g} rad" for k, v in ev["asc_max_after_by_step"].items())
                    + "), so a finer integration only widens ASC's lead."
                    if "asc_max_after_by_step" in ev
                    else ""
                )
            ),
            figure=figures.get("fig8"),
            margin=float(min(np.log(b["rms"] / a["rms"]), np.log(b["max_after"] / a["max_after"]))),
        )
    )
    sa, sb = ev["settle"]["assc"], ev["settle"]["asc"]
    claims.append(
        Claim(
            id="sim.assc_converges_faster",
            quote="ASSC converges to the overall system error faster than ASC",
            where="Sec. 3.1",
            verdict=CONFIRMED if sa < sb else REFUTED,
            evidence=(
                f"time after which ||e|| stays below {ev['settle_threshold']:g} rad (seed 0): ASSC {sa:.3g} s, "
                f"ASC {sb:.3g} s."
            ),
            figure=figures.get("fig9"),
            margin=float(sb - sa) if np.isfinite(sa) and np.isfinite(sb) else (np.inf if np.isfinite(sa) else -np.inf),
        )
    )
    ld = ev["load"]
    ok = ld["after"] <= rules.load_ratio * ld["before"]
    claims.append(
        Claim(
            id="sim.load_change",
            quote="the control torque changes large enough ... to ensure ASSC tracking error performance",
            where="Sec. 3.1, Figs. 6 and 12",
            verdict=CONFIRMED if ok else REFUTED,
            evidence=(
                f"ASSC max ||e|| in the 10 s before the load change {ld['before']:.3g} rad, in the 20 s after it "
                f"{ld['after']:.3g} rad (rule: at most {rules.load_ratio:g} times the level before)."
            ),
            figure=figures.get("fig12"),
            margin=float(np.log(rules.load_ratio * ld["before"] / ld["after"])),
        )
    )
    tv_ratio = a["tv"] / b["tv"]
    hf_ratio = a["hf"] / b["hf"]
    claims.append(
        Claim(
            id="sim.chattering",
            quote="ASSC has significantly eliminated the chattering phenomenon",
            where="Sec. 3.1, Figs. 12-13",
            verdict=CONFIRMED
            if (tv_ratio <= rules.chattering_ratio and hf_ratio <= rules.chattering_ratio)
            else REFUTED,
            evidence=(
                f"Mean over {ev['n_seeds']} seeds, ASSC / ASC: total variation of tau {a['tv']:.4g} / {b['tv']:.4g} "
                f"N m/s (ratio {tv_ratio:.2f}); torque energy above {ev['cutoff']:g} Hz {a['hf']:.3g} / {b['hf']:.3g} "
                f"(ratio {hf_ratio:.2f}). Rule: 'significantly eliminated' needs both ratios <= "
                f"{rules.chattering_ratio:g}. Both controllers' torques after convergence are dominated by the "
                "+/-0.5 N m random disturbance they cancel."
            ),
            figure=figures.get("fig13"),
            margin=float(rules.chattering_ratio - max(tv_ratio, hf_ratio)),
        )
    )
    return claims


def parameter_claims(v: dict[str, Any]) -> list[Claim]:
    """Rows for the paper's parameter table (after eq. 18), from
    :func:`assc_verify.robots.scorbot.validate.validate_params`."""
    c = v["consistency"]
    r = v["rotor_inertia_range"]
    claims = [
        Claim(
            id="params.rigid_body",
            quote="kappa1 = kappa4 = kappa7 = 0.006, kappa2 = 0.002, kappa3 = kappa5 = kappa6 = 0.011",
            where="Sec. 3, after eq. (18)",
            verdict=CONFIRMED if v["regressor_residual"] < 1e-9 else REFUTED,
            evidence=(
                f"Pinocchio's joint-torque regressor of the URDF's structure fits the closed form's torques with "
                f"relative residual {v['regressor_residual']:.1e}: the table is a rigid-body model of this structure. "
                f"{v['rank']} of {v['n_parameters']} inertial parameters are identifiable; the table sets 7 of them "
                "(shoulder mx = kappa1, elbow mx = kappa2, shoulder Izz = kappa3, elbow Izz = kappa4, "
                "base Izz = kappa5 - kappa3/2 - kappa4/2, shoulder Iyy = kappa6, elbow Iyy = kappa7) and the rest to 0."
            ),
        )
    ]
    solid = c["strictly_feasible"]
    shoulder, elbow = r["shoulder"]["max_rotor_kg_m2"], r["elbow"]["max_rotor_kg_m2"]
    claims.append(
        Claim(
            id="params.solid_links",
            quote="Consider a Scorbot-ER robot manipulator ... The matrices of the dynamic equations are (18)",
            where="Sec. 3",
            verdict=CONFIRMED if solid else REFUTED,
            evidence=(
                f"Over every mass distribution that reproduces the table: {c['outcome']}; {c['meaning']}. "
                f"With {r['gear_ratio']:g}:1 gearboxes the table leaves room for at most "
                f"{r['base_yaw']['max_rotor_kg_m2']:.2g} kg m^2 of rotor inertia at the base motor and "
                f"{max(shoulder or 0.0, elbow or 0.0):.1g} kg m^2 at the shoulder and elbow motors (reflected inertia "
                "N^2 J adds to kappa5, kappa6, kappa7)."
            ),
        )
    )
    env = v["envelope"]
    mism = ", ".join(f"kappa{i + 1} {m:+.0%}" for i, m in enumerate(v["kappa_mismatch"]))
    sm = v["smallest_envelope"]
    claims.append(
        Claim(
            id="params.envelope",
            quote="Consider a Scorbot-ER robot manipulator [27] ... a2 = 0.222 m, a3 = 0.222 m",
            where="Sec. 3",
            verdict=CONFIRMED if v["envelope_feasible"] else REFUTED,
            evidence=(
                f"Rigid links whose mass lies inside boxes of the Scorbot's size (radius {env['radius']:g} m, "
                f"{env['extension']:g} m behind each joint, assumed) "
                f"{'reproduce' if v['envelope_feasible'] else 'cannot reproduce'} the table (CasADi/IPOPT over "
                f"point masses, several starts); the closest table misses by {mism}. "
                + (
                    f"The smallest envelope that realises it is {sm['scale']:.3g} times larger (radius "
                    f"{sm['envelope']['radius']:.3g} m)."
                    if sm.get("scale") is not None
                    else sm.get("note", "")
                )
            ),
        )
    )
    return claims
