"""The simulation claims of Sec. 3.1 as functions of the assumed values.

:func:`simulation_evidence` runs ASSC and ASC on the paper's scenario with the values of an
:class:`~assc_verify.study.assumptions.Inputs` and measures what the claims' rules read;
:func:`judge_simulation` turns that into the claims.  The report, the notebooks and the robustness
sweep call these same functions; the report only adds figures and tables.

Assumptions read: ``assc.F``, ``asc.F``, ``asc.beta0``, ``scenario.disturbance_interval``,
``scenario.convergence_time``, ``scenario.chattering_cutoff``, the four ``rules.*`` thresholds, and
with printing precision the plant's ``model.kappa*``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from assc_verify.study.assumptions import Inputs
from assc_verify.study.claims import Claim, simulation_claims

INPUTS = (
    "assc.F",
    "asc.F",
    "asc.beta0",
    "scenario.disturbance_interval",
    "scenario.convergence_time",
    "scenario.chattering_cutoff",
    "rules.weights_band",
    "rules.settle_threshold",
    "rules.load_ratio",
    "rules.chattering_ratio",
)
"""The assumptions the simulation claims depend on (besides the plant's kappas)."""

CLAIM_IDS = (
    "sim.weights_converge",
    "sim.approx_1e-5",
    "sim.assc_tracks_better",
    "sim.assc_converges_faster",
    "sim.load_change",
    "sim.chattering",
)


@dataclass
class SimulationStudy:
    """What :func:`simulation_evidence` measured.

    Attributes:
        evidence: the numbers the claims' rules read (see :func:`~assc_verify.study.claims.simulation_claims`).
        runs: controller name -> :class:`~assc_verify.simulation.run.Run` on the scenario's own seed.
        per_seed: controller name -> one summary per disturbance seed.
        approximation: ||psi - psi_hat|| of ASSC's run along its log [N m].
        engine_check, step_study: the engine cross-check and step-size study (with ``extras``).
    """

    evidence: dict[str, Any]
    runs: dict[str, Any]
    per_seed: dict[str, list[dict[str, Any]]]
    approximation: np.ndarray
    engine_check: dict[str, Any] = field(default_factory=dict)
    step_study: dict[str, Any] = field(default_factory=dict)


def _finite_or_inf(x: float | None) -> float:
    """A metric a divergent run could not give counts as infinitely bad."""
    return float("inf") if x is None or not np.isfinite(x) else float(x)


def _weight_settle(run: Any, sc: Any, band: float) -> tuple[float, float]:
    """Settling time into ``band`` of the mean of W over the 10 s before the load change, and the largest deviation."""
    from assc_verify.simulation.metrics import settling_time

    t = run.result.t
    pre = t < sc.load_time
    ref = pre & (t >= sc.load_time - 10.0)
    Wbar = run.result.W[ref].mean(axis=0)
    dev = np.linalg.norm(run.result.W[pre] - Wbar, axis=1) / max(np.linalg.norm(Wbar), 1e-300)
    late = t[pre] >= sc.convergence_time
    return settling_time(t[pre], dev, band), float(dev[late].max()) if late.any() else float("nan")


def simulation_evidence(
    inputs: Inputs | None = None,
    *,
    seed: int = 0,
    seeds: Sequence[int] = range(4),
    extras: bool = False,
    workers: int | None = 1,
    controllers: Sequence[str] = ("assc", "asc"),
) -> SimulationStudy:
    """Run and measure the paper's scenario for the simulation claims.

    Args:
        inputs: the assumed values (default: every default).
        seed: the disturbance seed of the single runs (settling, load change, weights, approximation).
        seeds: the disturbance seeds whose runs are averaged for tracking and chattering.
        extras: also run what only the report's text uses: ASSC without disturbance, ASC at half and a
            quarter of the step, the engine cross-check and the step-size study.
        workers: processes for the seeded runs (1: in this process, as a sweep's task does).
        controllers: also run these on the scenario's seed (the report's comparison table runs all).
    """
    from assc_verify._check import integer
    from assc_verify.simulation.metrics import approximation_error, settling_time

    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__iter__"):
        from assc_verify.errors import ArgumentTypeError

        raise ArgumentTypeError("seeds", seeds, "a sequence of disturbance seeds")
    seeds = tuple(integer("seeds", s, 0) for s in seeds)
    if not seeds:
        from assc_verify.errors import OptionError

        raise OptionError("seeds", seeds, "give at least one disturbance seed (the claims compare means over them)")
    from assc_verify.simulation.run import batch, compare_engines, simulate, step_study

    inputs = inputs or Inputs()
    rules = inputs.rules()
    params = inputs.paper() if any(k.startswith("model.") for k in inputs.values) else None
    sc = inputs.scenario(seed=seed)
    ctrl = {name: inputs.controller(name) for name in dict.fromkeys(("assc", "asc", *controllers))}
    runs = {name: simulate(c, sc, params=params) for name, c in ctrl.items()}
    a, b = runs["assc"], runs["asc"]
    stats: dict[str, dict[str, float]] = {}
    per_seed: dict[str, list[dict[str, Any]]] = {}
    for name in ("assc", "asc"):
        rows, wall = batch(ctrl[name], sc, seeds=seeds, workers=workers, params=params)
        per_seed[name] = rows
        stats[name] = {
            "rms": float(np.mean([_finite_or_inf(r["rms_error"]) for r in rows])),
            "max_after": float(np.mean([_finite_or_inf(r["max_error_after_convergence"]) for r in rows])),
            "tv": float(np.mean([_finite_or_inf(r["chattering_tv"]) for r in rows])),
            "hf": float(np.mean([_finite_or_inf(r["hf"]) for r in rows])),
            "wall_s": wall,
        }
    better_after = float(
        np.mean(
            [
                _finite_or_inf(x["max_error_after_convergence"]) < _finite_or_inf(y["max_error_after_convergence"])
                for x, y in zip(per_seed["assc"], per_seed["asc"], strict=True)
            ]
        )
    )
    t = a.result.t
    weights_settle, weights_dev = _weight_settle(a, sc, rules.weights_band)
    from assc_verify.robots.scorbot.robot import scorbot

    err = approximation_error(a.result, ctrl["assc"].gains.L2, scorbot(params=params))
    assert err is not None  # ASSC has an estimate psi_hat
    after = t >= sc.convergence_time
    en_a, en_b = np.linalg.norm(a.result.e, axis=1), np.linalg.norm(b.result.e, axis=1)
    before_win = (t >= sc.load_time - 10) & (t < sc.load_time)
    after_win = (t >= sc.load_time) & (t <= sc.load_time + 20)
    ev: dict[str, Any] = {
        "weights_settle": weights_settle,
        "weights_deviation": weights_dev,
        "weights_band": rules.weights_band,
        "approx_min": float(err[after].min()) if after.any() else float("inf"),
        "approx_median": float(np.median(err[after])) if after.any() else float("inf"),
        "assc": stats["assc"],
        "asc": stats["asc"],
        "n_seeds": len(list(seeds)),
        "assc_better_after_fraction": better_after,
        "settle": {
            "assc": settling_time(t, en_a, rules.settle_threshold),
            "asc": settling_time(t, en_b, rules.settle_threshold),
        },
        "settle_threshold": rules.settle_threshold,
        "load": {
            "before": float(en_a[before_win].max()) if before_win.any() else float("nan"),
            "after": float(en_a[after_win].max()) if after_win.any() else float("nan"),
        },
        "convergence_time": sc.convergence_time,
        "cutoff": sc.chattering_cutoff,
    }
    study = SimulationStudy(ev, runs, per_seed, err)
    if extras:
        quiet = simulate(ctrl["assc"], dataclasses.replace(sc, disturbance="none"), params=params)
        ev["weights_settle_no_disturbance"], ev["weights_deviation_no_disturbance"] = _weight_settle(
            quiet, sc, rules.weights_band
        )
        half = simulate(ctrl["asc"], dataclasses.replace(sc, step=sc.step / 2), params=params)
        quarter = simulate(ctrl["asc"], dataclasses.replace(sc, step=sc.step / 4), params=params)
        ev["asc_max_after_by_step"] = {
            f"{sc.step:g}": b.metrics.max_error_after_convergence,
            f"{sc.step / 2:g}": half.metrics.max_error_after_convergence,
            f"{sc.step / 4:g}": quarter.metrics.max_error_after_convergence,
        }
        one_second = dataclasses.replace(sc, duration=1.0)
        study.engine_check = {
            "ctc": compare_engines("ctc", dataclasses.replace(one_second, disturbance="none")),
            "assc": compare_engines(ctrl["assc"], one_second),
            "asc": compare_engines(ctrl["asc"], one_second),
        }
        study.step_study = {name: step_study(ctrl[name], sc) for name in ("assc", "asc")}
    return study


def judge_simulation(
    inputs: Inputs | None = None, *, seed: int = 0, seeds: Sequence[int] = range(4), workers: int | None = 1
) -> list[Claim]:
    """The six simulation claims judged at these assumed values (a pure function of its arguments)."""
    inputs = inputs or Inputs()
    study = simulation_evidence(inputs, seed=seed, seeds=seeds, workers=workers)
    return simulation_claims(study.evidence, {}, inputs.rules())
