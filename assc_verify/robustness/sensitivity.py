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
from assc_verify.robustness.flips import flips_text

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
    flip_points: list[dict[str, Any]] | None = None
    """From the defaults, where the verdict flips moving one assumption it reads (:mod:`assc_verify.robustness.
    flips`); None where not searched."""
    driver_names: list[str] | None = None
    """The drivers (:func:`forward_drivers`); None: every assumption whose index clears the floor."""

    @property
    def drivers(self) -> list[str]:
        """The assumptions named as drivers, most influential first: each one's index clears the noise floor on
        what the stronger drivers' main effects leave of the output (:func:`forward_drivers`)."""
        if self.driver_names is not None:
            return list(self.driver_names)
        return [s["assumption"] for s in self.sensitivity if s.get("clears_floor")]

    def summary(self) -> str:
        """One line for the report's claims table: an assumption is named only where its index clears the noise
        floor; otherwise the line says the design is too small to rank them."""
        if self.robust:
            return f"robust ({self.default_verdict} at all {self.points} points)" + self._flips()
        other = max((v for v in self.shares if v != self.default_verdict), key=lambda v: self.shares[v])
        text = f"fragile: {other} at {self.shares[other]:.0%} of points"
        top = self.drivers[:2]
        if top:
            text += f", flips with {' and '.join(top)}"
            if self.boundary and self.boundary_rule and self.boundary_rule["assumption"] in top:
                text += f" (best single threshold: {self.boundary})"
            return text + self._flips()
        need = points_to_rank(self.sensitivity, self.points)
        return (
            text
            + (
                f"; {self.points} points are too few to rank what it reads (no index clears the noise floor"
                + (f"; about {need} points would rank the largest)" if need else ")")
            )
            + self._flips()
        )

    def _flips(self) -> str:
        """What the flip-point search found, and whether the sweep's best single threshold agrees with it."""
        text = flips_text(self.flip_points)
        if not text:
            return ""
        text = f"; {text}"
        rule = self.boundary_rule
        if self.flip_points and rule is not None and self.boundary and rule["assumption"] in self.drivers[:2]:
            same = [f for f in self.flip_points if f["assumption"] == rule["assumption"]]
            if not any(abs(math.log(f["value"] / rule["threshold"])) < 0.1 for f in same if f["value"] > 0):
                text += " (not where the sweep's best single threshold puts it)"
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
            "drivers": self.drivers,
            "boundary": self.boundary,
            "boundary_rule": self.boundary_rule,
            "points": self.points,
            "summary": self.summary(),
            "figure": self.figure,
            "flip_points": self.flip_points,
        }


PERMUTATIONS = 50
"""Random permutations of the output whose indices make the noise floor."""
BOOTSTRAP = 100
"""Resamples of the design's points for an index's confidence interval."""


def _indices(
    method: str, unit: np.ndarray, y: np.ndarray, names: list[str], seed: int, resamples: int = BOOTSTRAP
) -> tuple[np.ndarray, np.ndarray]:
    """Each column's index and its 95 % confidence half-width from ``resamples`` bootstrap resamples (SALib's
    for RBD-FAST; of the points for the rank correlation)."""
    if method == "rbd_fast":
        from SALib.analyze import rbd_fast

        problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
        M = max(1, min(10, len(y) // 8))
        with np.errstate(invalid="ignore", divide="ignore"):  # a resample of a flat output has no variance
            res = rbd_fast.analyze(problem, unit, y, M=M, num_resamples=resamples, conf_level=0.95, seed=seed)
        idx = np.nan_to_num(np.asarray(res["S1"], dtype=float))
        half = np.nan_to_num(np.asarray(res["S1_conf"], dtype=float), nan=np.inf)
        return idx, half
    from scipy.stats import spearmanr

    def rho(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        out = np.zeros(u.shape[1])
        for k in range(u.shape[1]):
            if np.ptp(u[:, k]) > 0 and np.ptp(v) > 0:
                r = spearmanr(u[:, k], v).statistic
                out[k] = abs(float(r)) if np.isfinite(r) else 0.0
        return out

    idx = rho(unit, y)
    rng = np.random.default_rng(seed)
    boot = np.array([rho(unit[b], y[b]) for b in (rng.integers(0, len(y), len(y)) for _ in range(resamples))])
    lo, hi = np.percentile(boot, [2.5, 97.5], axis=0)
    return idx, np.maximum(idx - lo, hi - idx)


def sensitivity(design: Design, y: np.ndarray, seed: int = 0) -> tuple[str, list[dict[str, Any]]]:
    """Indices of each assumption on the output ``y`` (one value per point), most influential first, with their
    uncertainty and the noise floor.

    RBD-FAST first-order indices (SALib) from the design's own points when there are at least
    :data:`RBD_MIN_SAMPLES`, else the absolute Spearman rank correlation (scipy).  Each row has the index, its
    95 % confidence interval (``interval``), the noise floor (``floor``: the 95th percentile, over
    :data:`PERMUTATIONS` random permutations of ``y``, of the largest index any column gets; what the design
    gives an output that depends on nothing) and whether the interval lies above it (``clears_floor``): only
    such an assumption is named as a driver.  A constant output has no sensitivity to anything (every index 0,
    none clears).
    """
    names = [a.name for a in design.assumptions]
    method = "rbd_fast" if design.samples >= RBD_MIN_SAMPLES else "spearman"
    if not names:  # a claim that reads none of the swept assumptions
        return method, []
    y = np.asarray(y, dtype=float)
    if np.ptp(y) == 0 or not np.all(np.isfinite(y)):
        finite = np.isfinite(y)
        if finite.sum() < 3 or np.ptp(y[finite]) == 0:
            zero = {"index": 0.0, "interval": [0.0, 0.0], "floor": 0.0, "clears_floor": False}
            return method, [{"assumption": n, **zero} for n in names]
        y = np.where(finite, y, np.nanmax(np.abs(y[finite])) * np.sign(np.nan_to_num(y, posinf=1, neginf=-1)))
    idx, half = _indices(method, design.unit, y, names, seed)
    rng = np.random.default_rng(seed + 1)
    null = [
        np.max(_indices(method, design.unit, rng.permutation(y), names, seed + 2 + k, resamples=2)[0])
        for k in range(PERMUTATIONS)
    ]
    floor = float(max(0.0, np.percentile(null, 95)))
    rows = [
        {
            "assumption": n,
            "index": max(0.0, float(i)),
            # SALib gives no interval where a resample has no variance: then the index cannot clear the floor
            "interval": [float(i - h), float(i + h)] if np.isfinite(h) else [None, None],
            "floor": floor,
            "clears_floor": bool(np.isfinite(h) and i - h > floor),
        }
        for n, i, h in zip(names, idx, half, strict=True)
    ]
    return method, sorted(rows, key=lambda r: -r["index"])


def _main_effect(u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The part of ``y`` one column ``u`` (on the unit scale of its range) explains alone: a cubic least-squares
    fit in u (a smooth main effect; a step in a verdict is followed to within the design's spacing)."""
    return np.polyval(np.polyfit(u, y, 3), u)


def forward_drivers(design: Design, y: np.ndarray, rows: list[dict[str, Any]], seed: int = 0) -> list[str]:
    """The drivers of ``y``, strongest first, each one's index clearing the noise floor on what the stronger
    ones leave.

    A space-filling design of few points ties its columns to one another (a Sobol net's columns are digit
    permutations of each other), so an output that one assumption drives can give another column a large index
    that a permutation of the output (the noise floor) never does.  So: the strongest assumption whose interval
    clears the floor is a driver; its main effect (:func:`_main_effect`) is taken out of ``y``; the indices of
    the rest are computed again on what is left, against that residual's own floor; and so on while one clears
    it.  ``rows``: :func:`sensitivity`'s rows of ``y``.
    """
    names = [a.name for a in design.assumptions]
    first = [r["assumption"] for r in rows if r.get("clears_floor")]
    if not first:
        return []
    drivers = [first[0]]
    resid = np.asarray(y, dtype=float) - _main_effect(design.unit[:, names.index(first[0])], y)
    scale = max(float(np.ptp(y)), 1e-300)
    while len(drivers) < len(names) and np.ptp(resid) > 1e-9 * scale:
        _, again = sensitivity(design, resid, seed)
        nxt = [r["assumption"] for r in again if r.get("clears_floor") and r["assumption"] not in drivers]
        if not nxt:
            break
        drivers.append(nxt[0])
        resid = resid - _main_effect(design.unit[:, names.index(nxt[0])], resid)
    return drivers


def points_to_rank(rows: list[dict[str, Any]], points: int) -> int | None:
    """About how many points a design needs for its largest index to clear the noise floor, if its half-width
    shrinks as 1/sqrt(points) (the next power of two); None where the index does not exceed the floor."""
    if not rows:
        return None
    top = rows[0]
    i, lo, floor = top["index"], top["interval"][0], top["floor"]
    if lo is None or i <= floor or not np.isfinite(lo):
        return None
    need = points * ((i - lo) / (i - floor)) ** 2
    return int(2 ** math.ceil(math.log2(max(need, points + 1))))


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
        y = np.array(margins, dtype=float) if all(m is not None for m in margins) else np.zeros(len(results))
        of = "margin" if all(m is not None for m in margins) else "verdict"
        rule = None
    else:
        confirmed = np.array([v == CONFIRMED for v in verdicts])
        y = confirmed.astype(float)
        of = "verdict"
        rule = best_threshold(design, confirmed)
    method, sens = sensitivity(design, y, seed)
    for s in sens:
        s["method"] = method
    finite = np.all(np.isfinite(y))
    drivers = forward_drivers(design, y, sens, seed) if finite else [s["assumption"] for s in sens if s["clears_floor"]]
    return ClaimRobustness(
        cid, group, dv, shares, robust, sens, of, None if rule is None else _rule_text(rule), rule, len(results),
        driver_names=drivers,
    )  # fmt: skip
