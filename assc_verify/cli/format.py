"""What the commands print: one JSON object with ``--json``, else text, and the lines on stderr (progress,
warnings, errors cut to one line).  Each command hands its result to one function here."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from assc_verify.files import to_jsonable

LINE_CHARS = 600
"""Longest error line [characters]; a library message quotes each value cut already (errors.shown), this
catches what argparse or a dependency quotes whole."""


def cut(text: str) -> str:
    return text if len(text) <= LINE_CHARS else f"{text[: LINE_CHARS - 40]}... ({len(text):,} characters)"


def one_line(text: object) -> str:
    return cut(" ".join(str(text).split()))


def progress(msg: str) -> None:
    """A progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def note(msg: str) -> None:
    """A line on stderr that says what is about to happen or what was decided."""
    print(msg, file=sys.stderr)


RESULTS: list[Any] = []
"""Where :func:`print_json` writes, while a command runs with ``--json`` (:func:`json_to_its_own_stream`): the
real standard output, kept for the JSON alone while anything else printed there (a user's print) goes to
standard error."""


def print_json(data: Any) -> None:
    """``data`` as one indented JSON object on stdout (NumPy values converted, non-finite floats as strings)."""
    print(json.dumps(to_jsonable(data), indent=2), file=RESULTS[-1] if RESULTS else sys.stdout)


def fmt_phi(x: list[float]) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in x) + "]"


def per_joint(x: list[float] | None, fmt: str = ".3g", unit: str = "") -> str:
    if x is None:
        return "n/a (no converged part: the run ends or diverges before the convergence time)"
    return ", ".join(format(v, fmt) for v in x) + unit


def inconsistent_links_warning(bad: list[Any], robot: Any) -> None:
    """The audit's inconsistent links of a robot's URDF, in one warning line on stderr (none: nothing)."""
    if bad:
        listed = "; ".join(f"{a.name}: {a.verdict.removeprefix('inconsistent: ')}" for a in bad)
        print(
            f"warning: {len(bad)} link(s) of {robot.name if robot else 'the robot'} are not physically consistent "
            f"({listed}); the run uses them as given (assc-verify audit says more)",
            file=sys.stderr,
        )


# ----------------------------------------------------------------------------- one text per command
def crosscheck(res: Any, side: str) -> None:
    """The cross-check as text; ``side`` names the closed form's column ("paper" for eq. (18), "model")."""
    t = res.tolerance
    print(f"Cross-check of {res.extra['model']} against {res.urdf}")
    print(f"  {res.samples} samples, seed {res.seed}; a term agrees when max error <= {t.rtol:g} x its scale")
    print(f"  {'term':<6}{'max abs err':>14}{'max rel err':>14}  agrees")
    for name, term in res.terms.items():
        print(f"  {name:<6}{term.max_abs_err:>14.2e}{term.max_rel_err:>14.2e}  {'yes' if term.agree else 'NO'}")
    sym, pd = res.symmetric, res.positive_definite
    print(
        f"  M symmetric: {side} {sym['paper']}, URDF {sym['urdf']}; positive definite: {side} {pd['paper']}, "
        f"URDF {pd['urdf']} (smallest eigenvalue: {side} {res.min_eigenvalue['paper']:.4g}, "
        f"URDF {res.min_eigenvalue['urdf']:.4g} kg m^2)"
    )
    print(
        f"  Property 2, dM/dt - 2C skew: {side} {res.skew_paper.holds} (max |N+N^T| {res.skew_paper.max_abs:.1e}), "
        f"URDF {res.skew_urdf.holds} ({res.skew_urdf.max_abs:.1e})"
    )
    print(
        f"  C is the Christoffel matrix of M: {side} {res.christoffel_paper.holds}, URDF {res.christoffel_urdf.holds}"
    )
    print(
        f"  G is the gradient of a potential: {res.gravity.is_gradient}; "
        f"of the URDF's potential: {res.gravity.matches_urdf_potential}"
    )
    p1 = res.property1
    print(
        f"  Property 1: m_min {p1.m_min.value:.5g}, m_max {p1.m_max.value:.5g} kg m^2; "
        f"||C|| <= {p1.c_C.value:.5g} ||dphi||, b_C {p1.b_C.value:.5g} for |dq_i| <= {max(p1.velocity_box):g} rad/s; "
        f"b_G {p1.b_G.value:.5g} N m" + (" (sampled)" if p1.grid == 0 else "")
    )
    if "regressor_residual" in res.extra:
        x = res.extra
        print(
            f"  rigid body of the URDF's structure: {x['fits_structure']} (regressor fit residual "
            f"{x['regressor_residual']:.2e}, rank {x['regressor_rank']} of {x['regressor_parameters']})"
        )
    if res.agree:
        print(f"AGREE: every term within tolerance ({res.wall_time_s:.2f} s)")
    else:
        for name in res.disagreeing:
            term = res.terms[name]
            print(
                f"DISAGREE {name}: max rel error {term.max_rel_err:.2e} at sample {term.worst_sample}, "
                f"phi {fmt_phi(term.worst_phi)} rad, dphi {fmt_phi(term.worst_dphi)} rad/s"
            )


def mujoco(res: Any, robot: Any) -> None:
    print(f"MuJoCo against Pinocchio and {robot.dynamics.name}: {robot.describe()}")
    print(f"  {res.samples} samples, seed {res.seed}; agreement when max error <= {res.rtol:g} x the term's scale")
    for k in res.max_rel:
        print(f"  {k:<5} vs Pinocchio {res.max_rel[k]:.2e}   vs the model {res.max_rel_model[k]:.2e}")
    print("AGREE" if res.agree else "DISAGREE")


def trajectory(s: dict[str, Any], out: str | None) -> None:
    print(f"eq. (19) circle, {s['n_samples']} samples over {s['duration_s']:g} s, elbow {s['elbow']}")
    print(f"  max |FK(q) - p| (Pinocchio FK): {s['max_fk_residual']:.2e} m")
    print(f"  min singular value of J: {s['min_singular_value']:.4g} m/rad at t = {s['t_min_singular_value']:g} s")
    print(f"  within joint limits: {s['within_limits']}")
    print(f"  phi min {fmt_phi(s['phi_min'])} rad, max {fmt_phi(s['phi_max'])} rad")
    print(f"  |dphi| max {fmt_phi(s['dphi_max_abs'])} rad/s, |ddphi| max {fmt_phi(s['ddphi_max_abs'])} rad/s^2")
    print(f"  wall time {s['wall_time_s']:.3f} s" + (f"; wrote {out}" if out else ""))


def simulate(s: dict[str, Any], m: Any, plot: str | None) -> None:
    def num(name: str, fmt: str, factor: float = 1.0) -> str:
        v = getattr(m, name)
        return "n/a" if v is None else format(v * factor, fmt)

    print(
        f"{s['controller']} on the {s['engine']} engine: {s['duration_s']:g} s at step {s['step_s']:g} s, "
        f"wall {s['wall_time_s']:.2f} s (real-time factor {s['real_time_factor']:.1f})"
    )
    if s["diverged"]:
        print(f"DIVERGED at t = {s['diverged_at_s']:.4g} s")
    print(
        f"  RMS |e| {m.rms_error:.4g} rad; after t = {m.convergence_time:g} s: max |e| "
        f"{num('max_error_after_convergence', '.3g')} rad, "
        f"max |ebar| {num('max_sync_error_after_convergence', '.3g')} rad, "
        f"max Cartesian error {num('max_cartesian_error_after_convergence', '.3g', 1e3)} mm"
    )
    print(
        f"  chattering: total variation {num('chattering_tv', '.4g')} N m/s, energy above "
        f"{m.chattering_cutoff:g} Hz {num('chattering_hf_energy', '.3g')} N^2 m^2; "
        f"peak torque {m.peak_torque:.4g} N m; final ||W_hat|| {m.final_weight_norm:.4g}"
    )
    for reason in sorted(set(m.unavailable.values())):
        names = ", ".join(k for k, v in m.unavailable.items() if v == reason)
        print(f"  not available ({reason}): {names}")
    if m.approximation_error_final is not None:
        print(
            f"  ||psi - psi_hat||: final {m.approximation_error_final:.3g}, "
            f"smallest {m.approximation_error_min:.3g} N m"
        )
    if plot is not None:
        print(f"  figures in {plot}")


def stability(d: dict[str, Any]) -> None:
    print(
        f"Wm = {d['Wm']:.4g}, eps_m = {d['eps_m']:.4g} N m, b_d = {d['b_d']:.4g} N m; beta needed eps_m + b_d = "
        f"{d['beta_proof']:.4g}, fuzzy beta in [{d['beta_range'][0]:.3g}, {d['beta_range'][1]:.3g}] N m"
    )
    print(f"eta1 = {d['eta1']:.4g}, eta2 = {d['eta2']:.4g}; corrected eta1 (fuzzy beta) = {d['corrected_eta1']:.4g}")
    for key, label in (
        ("paper_claim_holds", "claim as the proof assumes (beta = eps_m + b_d)"),
        ("fuzzy_beta_claim_holds", "claim for the fuzzy beta the paper runs"),
    ):
        print(f"{label}: {'holds (no counterexample found)' if d[key] else 'FAILS'}")
    for name, ce in d["counterexamples"].items():
        if ce is not None:
            print(
                f"  counterexample ({name}): ||s|| = {ce['s_norm']:.4g}, ||W~|| = {ce['Wt_norm']:.4g}, "
                f"dL/dt = {ce['dLdt']:.3g}, t = {ce['t']:.4g} s, tau_d = {fmt_phi(ce['tau_d'])}"
            )
    print(f"corrected bound holds: {d['corrected_claim_holds']}")
    print(
        "equations as printed: "
        + ", ".join(f"({k}) {'holds' if v else 'does not hold'}" for k, v in d["equations"].items())
    )
    cert = d.get("certified")
    if cert is not None:
        e = cert["eps_m"]
        print(
            f"certified: eps_m in [{e['found']:.5g}, {e['bound']:.5g}] N m (gap {e['gap']:.1%}, {e['boxes']} boxes, "
            f"{e['wall_time_s']:.0f} s); beta condition {cert['beta_condition']:.5g} N m; "
            f"||dM/dt - 2C + (.)^T||_F <= {cert['skew']['bound']:.3g}"
        )
        print(f"eps_m's enclosed operations (its assumptions): {e['assumptions']}")
        print(
            f"certified: dL/dt < 0 for ||s|| > {cert['eta1_proof']:.5g} (constant beta >= the condition), "
            f"> {cert['eta1_fuzzy']:.5g} (fuzzy beta); for s != 0 and ||W~|| > {cert['eta2_proof']:.4g} / "
            f"{cert['eta2_fuzzy']:.4g}"
        )
        box = cert["box"]
        print(
            "certified box of counterexamples (fuzzy beta): "
            + (
                "none"
                if box is None
                else f"||s|| in [{box['s_norm'][0]:.4g}, {box['s_norm'][1]:.4g}] > eta1, dL/dt in "
                f"[{box['dLdt'][0]:.3g}, {box['dLdt'][1]:.3g}], {box['radius']:.2g} of the domain's scales"
            )
        )
    if d["max_stable_sample_time_s"] is not None:
        for name, v in d["max_stable_sample_time_s"].items():
            print(
                f"max stable ZOH period {name}: {v * 1e3:.3g} ms (simulation), "
                f"{d['max_stable_sample_time_linearised_s'][name] * 1e3:.3g} ms (linearised)"
            )


def candidate(d: dict[str, Any], robot: Any) -> None:
    """``assc-verify stability --controller ... --lyapunov ...``: the search's outcome."""
    head = f"candidate {d['candidate']} along {d['controller']} on {robot.name}"
    if d["derivative"] != "exact":
        note(
            f"{d['candidate']} or {d['controller']} is NumPy-only: dV/dt by central differences, with their error bound"
        )
    ce = d["counterexample"]
    if ce is None:
        print(f"{head}: no state with dV/dt > 0 in {d['examples']} examples (searched, not certified)")
    else:
        print(
            f"{head}: FAILS: dV/dt = {ce['dVdt']:.4g} > 0 at t = {ce['t']:.4g} s, phi = {fmt_phi(ce['phi'])} rad, "
            f"dphi = {fmt_phi(ce['dphi'])} rad/s, ||e|| = {ce['e_norm']:.4g} rad (V = {ce['V']:.4g})"
        )
    if d.get("figure"):
        print(f"figure: {d['figure']}")
    cert = d.get("certified")
    if cert is None:
        return
    b = cert["sup_dVdt"]
    found = "no point" if b["found"] is None else f"{b['found']:.5g}"
    upper = "inf" if b["bound"] is None else f"{b['bound']:.5g}"
    bracket = f"sup dV/dt in [{found}, {upper}] ({b['boxes']} boxes over {', '.join(cert['coordinates'])})"
    print(f"enclosed operations (the certificate's assumptions): {b['assumptions']}")
    if cert["verdict"] == "decreases":
        print(f"certified: dV/dt < 0 on the whole region; {bracket}")
    elif cert["verdict"] == "increases":
        st = cert["state"]
        print(
            f"certified: dV/dt >= {st['dVdt']:.5g} > 0 at phi = {fmt_phi(st['phi'])} rad, "
            f"dphi = {fmt_phi(st['dphi'])} rad/s; {bracket}"
        )
        box = cert.get("box")
        if box is not None:
            from assc_verify.stability.candidate.certify import box_text

            print(f"certified: dV/dt >= {box['dVdt_lower']:.5g} > 0 on the whole box {box_text(box)} (rad, rad/s)")
    elif b["converged"]:
        print(
            f"not certified: {bracket}: the supremum is 0 to the bracket's width, so dV/dt < 0 cannot be shown on "
            "the whole region (dV/dt reaches or nears 0 in it: exclude such states with --outside-rate, "
            "--outside-error or --outside-signal)"
        )
    else:
        print(
            f"not certified: {bracket} still holds 0 at the budget (more --boxes; near a state where dV/dt = 0 no "
            "interval bound shows it <= 0: exclude such states with --outside-rate, --outside-error or "
            "--outside-signal; over wide angles the bound loses the terms' cancellations: narrow --angles)"
        )


def assumptions(table: list[Any]) -> None:
    for a in table:
        swept = "" if a.swept else "  (numerical setting, not swept)"
        print(f"{a.name:32} {a.default:<10g} [{a.low:g}, {a.high:g}] {a.scale:6} {a.unit:10} {a.reason}{swept}")


def claims(rows: list[dict[str, Any]]) -> None:
    """One line per claim: id, part, where, whether swept, what it reads."""
    for r in rows:
        stated = set(r.get("stated", ()))
        reads = ", ".join(f"{n} (stated)" if n in stated else n for n in r["reads"]) or "no assumed value"
        print(cut(f"{r['id']:32} {r['part']:8} {r['where']:34} {'swept' if r['swept'] else '     '}  reads {reads}"))


def robots(rows: list[dict[str, Any]], default: str) -> None:
    """One line per robot plug-in: name, joints, model, distribution; a plug-in that fails says why."""
    for r in rows:
        mark = " (default)" if r["name"] == default else ""
        if "error" in r:
            print(cut(f"{r['name'] + mark:22} does not build: {r['error']}  [{r['distribution']}]"))
            continue
        joints = f"{r['joints']} joints ({', '.join(r['joint_names'])})"
        print(cut(f"{r['name'] + mark:22} {joints:44} {r['dynamics']:18} [{r['distribution']}]"))
        if r.get("description"):
            print(cut(f"{'':22} {r['description']}"))
    print(
        "--robot also takes an example-robot-data name (ur5, panda, ...; `assc-verify audit --list` lists them) "
        "or a URDF path"
    )


def robustness(res: Any, out: str) -> None:
    robust = sum(c.robust for c in res.claims)
    print(
        f"{len(res.claims)} claims over {res.design.samples} points ({res.design.method}, seed {res.design.seed}, "
        f"{len(res.design.assumptions)} assumptions): {robust} robust, {len(res.claims) - robust} fragile; "
        f"{res.points_computed} tasks computed, {res.points_from_cache} from {out}/points, "
        f"{res.wall_time_s:.1f} s on {res.scheduler} ({res.workers} workers)"
    )
    for c in res.claims:
        index = {s["assumption"]: s["index"] for s in c.sensitivity}
        top = ", ".join(f"{n} {index[n]:.2f}" for n in c.drivers[:3])
        why = f"; most influential ({c.sensitivity_of}, {res.sensitivity_method}): {top}" if top else ""
        print(f"  {c.id:28} {c.summary()}{why}")
    print(f"wrote {Path(out) / 'robustness.json'}")


def audit(res: Any) -> None:
    print(f"{res.robot} ({res.path}): {len(res.links)} links, {res.n_inconsistent} inconsistent; parsers {res.parsers}")
    for link in res.links:
        pi = ", ".join(f"{v:.3g}" for v in link.principal_inertias)
        print(
            f"  {link.name:28s} m {link.mass:9.4g} kg  I ({pi})  min eig J {link.min_pseudo_inertia_eig:.2e}  "
            f"{link.verdict}"
        )
    if res.skew_max_abs is not None:
        print(
            f"dM/dt - 2C skew-symmetric (Pinocchio, random states): {res.skew_holds} "
            f"(max |N + N^T| {res.skew_max_abs:.1e})"
        )
    for n in res.notes:
        print(f"note: {n}")


def validate_params(d: dict[str, Any]) -> None:
    c = d["consistency"]
    print(
        f"regressor fit of eq. (18) to the URDF structure: residual {d['regressor_residual']:.2e} (relative); "
        f"{d['rank']} of {d['n_parameters']} parameters identifiable"
    )
    for name, value in d["base_parameters"].items():
        if abs(value) > 1e-12:
            print(f"  {name:16s} {value:.6g}")
    print(f"physical consistency: {c['outcome']} ({c['meaning']})")
    r = d["rotor_inertia_range"]
    for joint in ("base_yaw", "shoulder", "elbow"):
        j = r[joint]["max_rotor_kg_m2"]
        print(f"  largest rotor inertia the table allows, {joint}: {j:.3g} kg m^2 (gear {r['gear_ratio']:g}:1)")
    env = d["envelope"]
    mism = ", ".join(f"{m:+.1%}" for m in d["kappa_mismatch"])
    print(
        f"links inside the envelope (radius {env['radius']:g} m, {env['extension']:g} m behind each joint): "
        f"{'realisable' if d['envelope_feasible'] else 'not realisable'}; "
        f"closest table's mismatch per kappa1..7: {mism}"
    )
    s = d["smallest_envelope"]
    if s.get("scale") is not None:
        print(
            f"  smallest envelope that realises the table: {s['scale']:.3g} x (radius {s['envelope']['radius']:.3g} m)"
        )


def experiment(s: dict[str, Any], convergence_time: float) -> None:
    print(
        f"{s['controller']} emulated: {s['duration_s']:g} s at a {s['period_s']:g} s period, warm start "
        f"{s['warm_start']}, torque map {s['torque_map']}, wall {s['wall_time_s']:.2f} s"
    )
    if s["diverged"]:
        print(f"DIVERGED at t = {s['diverged_at_s']:.4g} s")
    after = per_joint(s["max_error_after_convergence"], unit=" rad")
    print(f"  max |e_i| after {convergence_time:g} s: {after}")
    print(f"  RMS e_i over the run: {per_joint(s['rms_error'], unit=' rad')}")
    print(f"  peak duty {per_joint(s['peak_duty'], '.2f')}; clipped {per_joint(s['saturated_fraction'], '.0%')}")
    print(f"  encoder step at the joint {s['quantisation_step_rad']:.3g} rad")
    for f in s.get("figures", []):
        print(f"  wrote {f}")


def codegen(d: dict[str, Any], controller: str, precision: str) -> None:
    print(f"{controller}, {precision} precision: wrote {', '.join(d['files'])}")
    errs = ", ".join(f"{k} {v:.1e}" for k, v in d["host_rel_error"].items())
    print(f"  host build against the library along {d['steps_checked']} steps: {errs}; "
          f"{'matches' if d['host_matches'] else 'DOES NOT MATCH'}")  # fmt: skip
    flips = d["rate_sign_flips"]
    if not d["host_matches"] and flips.get("steps"):
        w = ", ".join(f"{k} {v:.1e}" for k, v in flips["rel_error_without"].items())
        print(
            f"  why: at {flips['steps']} steps a joint rate in the paper's angles has another sign in single "
            f"precision ({flips['double_rate_exactly_zero']} of them exactly 0 in double: phi3 = q2 + q3 with "
            "the two motors moving by opposite counts), so the friction term kappa11..13 sgn(dphi) of eq. (18) "
            f"switches by 2 kappa; without those steps: {w} "
            f"({'within' if flips['explains_mismatch'] else 'still outside'} the tolerances)"
        )
    t = d["target"]
    if t:
        lo, hi = t["time_per_step_s"]
        print(f"  {t['machine']} (Cortex-M4F): {t['instructions_per_step']:.0f} instructions per step, "
              f"{lo * 1e6:.3g} to {hi * 1e6:.3g} us at 168 MHz, {t['code_bytes']} B code, "
              f"{t['stack_bytes']} B stack, outputs {'match' if t['matches_host'] else 'DO NOT MATCH'} "
              "the host's")  # fmt: skip
    elif d["target_note"]:
        print(f"  {d['target_note']}")


def report(summary: Any) -> None:
    v = summary.verdicts
    print(
        f"wrote {summary.report_md}, {summary.results_json}, {summary.findings_md.name}"
        + (f", {summary.index_html.name}" if getattr(summary, "index_html", None) else "")
        + f" and {len(summary.figures)} figures "
        f"in {summary.wall_time_s:.1f} s: {v['confirmed']} confirmed, {v['refuted']} refuted, "
        f"{v['not checkable']} not checkable"
    )
