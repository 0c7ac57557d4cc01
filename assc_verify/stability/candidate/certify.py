"""The certificate of a candidate: the interval branch and bound of sup dV/dt over a region (the package
docstring, :mod:`assc_verify.stability.candidate`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from assc_verify.errors import OptionError, UserModelError
from assc_verify.stability.candidate.search import Region, derivative_function, non_finite_error, signal_norm_function

if TYPE_CHECKING:
    from assc_verify.robot import Robot


@dataclass(frozen=True)
class CertifiedDecrease:
    """The certified branch and bound of a candidate's dV/dt over a region (:func:`certify_decrease`).

    Attributes:
        verdict: ``"decreases"`` (the certified supremum of dV/dt over the region is below 0: dV/dt < 0 at every
            state of it), ``"increases"`` (a state of the region where dV/dt > 0, on arb balls) or
            ``"undecided"`` (the bracket still holds 0 when the box budget ran out; e.g. a region that holds a
            state where dV/dt = 0, which no interval bound can show to be <= 0: exclude it with outside_error,
            outside_rate or outside_signal).
        bound: the bracket of sup dV/dt over the region (:class:`~assc_verify.certify.bnb.BoundResult`;
            ``found`` -inf when no evaluated point lay certainly inside the region).
        coordinates: the state's coordinates the search split, in the order of ``bound.argbest``.
        fixed: the coordinates none of dV/dt and the region's conditions depend on (or of zero width), and the
            value each was fixed at.
        state: where dV/dt > 0 was found (``"increases"``): t, phi, dphi, W and dV/dt; else None.
        controller, candidate: names.
        best: the state of ``found`` (the largest certified value at a point of the region), as ``state``; None
            when no evaluated point lay certainly inside the region.
        box: with ``"increases"``, a box around ``state`` that lies certainly inside the region and on which
            dV/dt > 0 at every state (:func:`refuting_box`): ``lower`` and ``upper`` (t, phi, dphi, W, as
            ``state``) and ``dVdt_lower``, the certified lower bound of dV/dt over it; None where no such box was
            found (the point alone is then the refutation).
    """

    verdict: str
    bound: Any
    coordinates: tuple[str, ...]
    fixed: dict[str, float]
    state: dict[str, Any] | None
    controller: str
    candidate: str
    best: dict[str, Any] | None = None
    box: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The certificate as ``stability --json`` writes it (infinite bounds as None)."""

        def finite(v: float) -> float | None:
            return float(v) if np.isfinite(v) else None

        b = self.bound.to_dict()
        b.update(found=finite(self.bound.found), bound=finite(self.bound.bound), gap=finite(self.bound.gap))
        return {
            "verdict": self.verdict,
            "sup_dVdt": b,
            "coordinates": list(self.coordinates),
            "fixed": self.fixed,
            "state": self.state,
            "controller": self.controller,
            "candidate": self.candidate,
            "best": self.best,
            "box": self.box,
        }


def box_text(box: dict[str, Any]) -> str:
    """A refuting box (:attr:`CertifiedDecrease.box`) in words: each joint's angle and rate range [rad, rad/s]
    (and t's and the weights' where the box gives them a width)."""
    lo, hi = box["lower"], box["upper"]
    parts = [
        f"{name}{i + 1} in [{a:.5g}, {b:.5g}]"
        for key, name in (("phi", "phi"), ("dphi", "dphi"), ("W", "W"))
        for i, (a, b) in enumerate(zip(lo[key], hi[key], strict=True))
        if key != "W" or b > a
    ]
    if hi["t"] > lo["t"]:
        parts.insert(0, f"t in [{lo['t']:.5g}, {hi['t']:.5g}] s")
    return ", ".join(parts)


REFUTING_WIDTH = 0.05
"""The first box :func:`refuting_box` tries: half-widths of this share of each side of the region's box."""


def refuting_box(
    F: Any, point: Any, lo: Any, hi: Any, conditions: Any, *, tries: int = 30
) -> tuple[Any, Any, float] | None:
    """(lower, upper, certified lower bound of dV/dt) of a box around ``point`` inside [lo, hi] on which dV/dt
    (the first output of ``F``) is certainly > 0 and every region condition (entry k >= r) certainly holds, on
    arb balls; or None.

    The box starts at half-widths of :data:`REFUTING_WIDTH` times each side and is halved until the enclosure
    (natural and mean-value forms, intersected) proves both, ``tries`` times at most.
    """
    point, lo, hi = (np.asarray(v, dtype=float) for v in (point, lo, hi))
    half = REFUTING_WIDTH * (hi - lo)
    for _ in range(tries):
        b_lo, b_hi = np.maximum(lo, point - half), np.minimum(hi, point + half)
        e = F.enclose([(b_lo, b_hi)])
        low = e.lower[0]
        if low[0] > 0 and all(low[k] >= r for k, r in conditions):
            return b_lo, b_hi, float(low[0])
        half = 0.5 * half
    return None


def _finite_at_samples(fn: Any, region: Region, n: int, nw: int, who: str, law: str, samples: int = 64) -> None:
    """Refuse a candidate or law that is not a finite number at states of the region (64 seeded random ones):
    its enclosure would be unbounded, and no verdict can come of it.

    Raises:
        UserModelError: the first such state, naming V or the law.
    """
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(region.phi_lower, dtype=float), np.asarray(region.phi_upper, dtype=float)
    for _ in range(samples):
        t = float(rng.uniform(0.0, region.t_max)) if region.t_max > 0 else 0.0
        ph, dph = rng.uniform(lo, hi), rng.uniform(-region.rate, region.rate, n)
        w = rng.uniform(-region.weight, region.weight, nw)
        v, dv = (float(np.asarray(o).ravel()[0]) for o in fn(t, ph, dph, w)[:2])
        if not (np.isfinite(v) and np.isfinite(dv)):
            raise non_finite_error(((t, ph.tolist(), dph.tolist(), w.tolist()), v, dv), who, law)


def certify_decrease(
    controller: Any,
    V: Callable[..., Any],
    robot: Robot,
    region: Region,
    *,
    setpoint: Any = None,
    max_boxes: int = 8000,
    rtol: float = 0.01,
    progress: bool = False,
    name: str = "",
) -> CertifiedDecrease:
    """The supremum of the candidate's exact dV/dt over the region, bracketed by the interval branch and bound
    of :mod:`assc_verify.certify` (a proof, where the search of :func:`search_decrease` is a search).

    The state x = (t, phi, dphi, W) ranges over the region's box; CasADi's dV/dt (:func:`derivative_function`)
    is enclosed on arb balls over each box (its natural and mean-value forms).  A box on which ||e||, ||de|| or
    the named signal's norm is certainly below the region's radius lies outside the region and is dropped; a
    point counts only where it is certainly inside.  It stops as soon as the sign of sup dV/dt is known (the
    bound below 0, or a point with dV/dt > 0), or at ``rtol``, or after ``max_boxes`` boxes.  Coordinates that
    neither dV/dt nor the region's conditions depend on (t for a set point and a fixed law, say) are fixed, so
    the boxes are cut only where it matters; the branch and bound is practical up to about six coordinates.

    Raises:
        OptionError: a region of another size than the robot, a signal the law does not have, a region with no
            state in it; UserModelError: a candidate or law that does not run on CasADi symbols (NumPy-only:
            its derivative by differences has no enclosure) or a candidate that is not a scalar.
    """
    import casadi as ca

    from assc_verify.certify.bnb import box_budget, maximise
    from assc_verify.certify.interval import IntervalFunction

    max_boxes = box_budget(max_boxes)
    n, nw = robot.n, controller.weight_count(robot.n)
    who = name or getattr(V, "__name__", "V")
    if len(region.phi_lower) != n:
        raise OptionError("region", region.phi_lower, f"needs {n} joint bounds for {robot.name}")
    region.check_holds_states(n)
    if region.signal:
        signal_norm_function(controller, robot, setpoint, region.signal)  # a signal the law does not have, by name
    try:
        fn = derivative_function(controller, V, robot, setpoint, name, region.signal)
    except UserModelError as exc:
        if "scalar" in exc.reason:
            raise
        need = "the certificate needs the candidate and the law written with ops (CasADi symbols)"
        raise UserModelError(who, need, "lyapunov candidate") from exc
    except Exception as exc:  # the law on symbols: whatever it raises is why it cannot be enclosed
        why = "it calls NumPy on them" if isinstance(exc, FutureWarning) else f"{type(exc).__name__}: {exc}"
        raise UserModelError(
            who,
            f"the certificate needs the candidate and the law {controller.name} written with ops (CasADi "
            f"symbols); {why}",
            "lyapunov candidate",
        ) from exc
    _finite_at_samples(fn, region, n, nw, who, controller.name)
    names = ["t", *[f"phi{i + 1}" for i in range(n)], *[f"dphi{i + 1}" for i in range(n)]]
    names += [f"W{i + 1}" for i in range(nw)]
    lo = np.concatenate([[0.0], region.phi_lower, np.full(n, -region.rate), np.full(nw, -region.weight)])
    hi = np.concatenate([[region.t_max], region.phi_upper, np.full(n, region.rate), np.full(nw, region.weight)])
    x = ca.SX.sym("x", lo.size)
    _, dV, _, e, de, sig = fn(x[0], x[1 : 1 + n], x[1 + n : 1 + 2 * n], x[1 + 2 * n :])
    radii = [(1, region.outside_error), (2, region.outside_rate), (3, region.outside_signal if region.signal else 0.0)]
    conditions = [(k, r) for k, r in radii if r > 0]
    outs = ca.vertcat(dV, e, de, sig)
    used = [k for k in range(lo.size) if hi[k] > lo[k] and ca.depends_on(outs, x[k])]
    fixed = {names[k]: float(0.5 * (lo[k] + hi[k])) for k in range(lo.size) if k not in used}
    if not used:
        used = [0]  # nothing varies: one coordinate of zero width
        fixed.pop(names[0])
    xs = ca.SX.sym("xs", len(used))
    full = [xs[used.index(k)] if k in used else ca.SX(fixed[names[k]]) for k in range(lo.size)]
    try:
        F = IntervalFunction(ca.Function("dVdt", [xs], [ca.substitute(outs, x, ca.vertcat(*full))]))
    except OptionError as exc:  # an operation without an interval form (a table lookup, as the fuzzy gain's)
        raise OptionError(
            "certify", f"{controller.name} / {who}", f"cannot be enclosed: dV/dt {exc.reason}; the search still applies"
        ) from exc

    res = maximise(
        F, lo[used], hi[used], rtol=rtol, max_boxes=max_boxes, progress=progress, outside=conditions, decide=0.0,
        label=f"dV/dt of {who}",
    )  # fmt: skip
    if not np.isfinite(res.bound) and res.bound < 0:
        raise region.empty()

    def state_of(point: Any) -> dict[str, Any]:
        """The state (t, phi, dphi, W) of a point of the searched coordinates, the fixed ones filled in."""
        p = dict(zip([names[k] for k in used], np.asarray(point).tolist(), strict=True))
        vec = [p.get(nm, fixed.get(nm)) for nm in names]
        return {"t": vec[0], "phi": vec[1 : 1 + n], "dphi": vec[1 + n : 1 + 2 * n], "W": vec[1 + 2 * n :]}

    best = {**state_of(res.argbest), "dVdt": res.found} if np.isfinite(res.found) else None
    verdict = "decreases" if res.bound < 0 else ("increases" if res.found > 0 else "undecided")
    state = best if verdict == "increases" else None
    box = None
    if state is not None:
        found = refuting_box(F, res.argbest, lo[used], hi[used], conditions)
        if found is not None:
            box = {"lower": state_of(found[0]), "upper": state_of(found[1]), "dVdt_lower": found[2]}
    coords = tuple(names[k] for k in used)
    return CertifiedDecrease(verdict, res, coords, fixed, state, controller.name, who, best, box)
