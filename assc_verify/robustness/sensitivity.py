"""What a sweep says about one claim: the share of each verdict, robust or fragile, the sensitivity of its
verdict or margin to each assumption, and the single threshold that best separates a fragile verdict."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from assc_verify.claims.core import CONFIRMED, VERDICTS
from assc_verify.robustness.design import Design

RBD_MIN_SAMPLES = 32  # below this, rank correlations (RBD-FAST's harmonics need the points)


@dataclass
class ClaimRobustness:
    """The sweep's finding on one claim (``to_dict`` is the JSON of ``assc-verify robustness``)."""

    id: str
    group: str
    default_verdict: str
    shares: dict[str, float]
    robust: bool
    sensitivity: list[dict[str, Any]]
    sensitivity_of: str
    boundary: str | None
    boundary_rule: dict[str, Any] | None
    points: int
    figure: str | None = None

    def summary(self) -> str:
        """One line for the report's claims table."""
        if self.robust:
            return f"robust ({self.default_verdict} at all {self.points} points)"
        other = max((v for v in self.shares if v != self.default_verdict), key=lambda v: self.shares[v])
        top = [s["assumption"] for s in self.sensitivity[:2] if s["index"] > 0]
        text = f"fragile: {other} at {self.shares[other]:.0%} of points, flips with {' and '.join(top) or '?'}"
        if self.boundary:
            text += f" (best single threshold: {self.boundary})"
        return text

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "group": self.group,
            "default_verdict": self.default_verdict,
            "shares": self.shares,
            "robust": self.robust,
            "sensitivity": self.sensitivity,
            "sensitivity_of": self.sensitivity_of,
            "boundary": self.boundary,
            "boundary_rule": self.boundary_rule,
            "points": self.points,
            "summary": self.summary(),
            "figure": self.figure,
        }


def sensitivity(design: Design, y: np.ndarray, seed: int = 0) -> tuple[str, list[dict[str, Any]]]:
    """Indices of each assumption on the output ``y`` (one value per point), most influential first.

    RBD-FAST first-order indices (SALib) from the design's own points when there are at least
    :data:`RBD_MIN_SAMPLES`, else the absolute Spearman rank correlation (scipy).  A constant output
    has no sensitivity to anything (every index 0).
    """
    names = [a.name for a in design.assumptions]
    method = "rbd_fast" if design.samples >= RBD_MIN_SAMPLES else "spearman"
    if not names:  # a claim that reads none of the swept assumptions
        return method, []
    y = np.asarray(y, dtype=float)
    if np.ptp(y) == 0 or not np.all(np.isfinite(y)):
        finite = np.isfinite(y)
        if finite.sum() < 3 or np.ptp(y[finite]) == 0:
            return method, [{"assumption": n, "index": 0.0} for n in names]
        y = np.where(finite, y, np.nanmax(np.abs(y[finite])) * np.sign(np.nan_to_num(y, posinf=1, neginf=-1)))
    if method == "rbd_fast":
        from SALib.analyze import rbd_fast

        problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
        M = max(1, min(10, design.samples // 8))
        with np.errstate(invalid="ignore", divide="ignore"):  # a resample of a flat output has no variance
            res = rbd_fast.analyze(problem, design.unit, y, M=M, num_resamples=20, seed=seed)
        idx = [max(0.0, float(v)) if np.isfinite(v) else 0.0 for v in res["S1"]]
    else:
        from scipy.stats import spearmanr

        idx = []
        for j in range(len(names)):
            rho = spearmanr(design.unit[:, j], y).statistic if np.ptp(design.unit[:, j]) > 0 else 0.0
            idx.append(abs(float(rho)) if np.isfinite(rho) else 0.0)
    rows = [{"assumption": n, "index": i} for n, i in zip(names, idx, strict=True)]
    return method, sorted(rows, key=lambda r: -r["index"])


def best_threshold(design: Design, confirmed: np.ndarray) -> dict[str, Any] | None:
    """The rule ``confirmed iff x < t`` (or ``x > t``) on one assumption that matches the most points."""
    best = None
    vals = design.values
    n = confirmed.size
    for j, a in enumerate(design.assumptions):
        order = np.argsort(vals[:, j], kind="stable")
        x, c = vals[order, j], confirmed[order].astype(int)
        below_conf = np.concatenate([[0], np.cumsum(c)])  # confirmed among the first k
        total = c.sum()
        for k in range(1, n):
            if x[k] == x[k - 1]:
                continue
            # rule "confirmed when x < t": first k confirmed, rest refuted
            lower = below_conf[k] + (n - k) - (total - below_conf[k])
            upper = (k - below_conf[k]) + (total - below_conf[k])
            t = math.sqrt(x[k - 1] * x[k]) if a.scale == "log" else 0.5 * (x[k - 1] + x[k])
            for hits, side in ((lower, "<"), (upper, ">")):
                if best is None or hits > best["matches"]:
                    best = {
                        "assumption": a.name,
                        "side": side,
                        "threshold": float(t),
                        "unit": a.unit,
                        "matches": int(hits),
                    }
    if best is not None:
        best["points"] = int(n)
    return best


def _rule_text(rule: dict[str, Any]) -> str:
    unit = "" if rule["unit"] in ("1", "") else f" {rule['unit']}"
    return (
        f"{CONFIRMED} when {rule['assumption']} {rule['side']} {rule['threshold']:.3g}{unit}, "
        f"{rule['matches']} of {rule['points']} points"
    )


def analyse_claim(
    cid: str, group: str, design: Design, results: list[dict], default: dict, seed: int = 0
) -> ClaimRobustness:
    """The robustness of one claim from the design's results and the default point's."""
    verdicts = [r["claims"][cid]["verdict"] for r in results]
    dv = default["claims"][cid]["verdict"]
    count = Counter(verdicts)
    shares = {v: count[v] / len(verdicts) for v in VERDICTS if count[v]}
    robust = set(verdicts) == {dv}
    if robust:
        margins = [r["claims"][cid]["margin"] for r in results]
        if all(m is not None for m in margins):
            method, sens = sensitivity(design, np.array(margins, dtype=float), seed)
            of = "margin"
        else:
            method, sens = sensitivity(design, np.zeros(len(results)), seed)
            of = "verdict"
        rule = None
    else:
        confirmed = np.array([v == CONFIRMED for v in verdicts])
        method, sens = sensitivity(design, confirmed.astype(float), seed)
        of = "verdict"
        rule = best_threshold(design, confirmed)
    for s in sens:
        s["method"] = method
    return ClaimRobustness(
        cid, group, dv, shares, robust, sens, of, None if rule is None else _rule_text(rule), rule, len(results)
    )
