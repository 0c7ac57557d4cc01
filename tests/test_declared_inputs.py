"""Each claim reads what it declares: moving every swept assumption (and every stated value with a what-if range)
a claim does not declare leaves its verdict and margin as they are.

Two computations that must agree, and their tolerance: a part's judgements at the defaults and at a point where
every assumption the claim (or the whole part) does not declare is moved to 80 % of its plausible range; the
verdicts exactly, the margins to 1e-12 relative (the computations are deterministic, so they are equal).

Runs that the moved values do not change are reused from the simulation cache, so the four parts take seconds.
"""

from __future__ import annotations

import math

import pytest

from assc_verify.claims import Inputs, parts
from assc_verify.claims.assumptions import assumptions, stated_values

SETTINGS = {"sim": {"seeds": (0,)}, "stab": {"examples": 10}, "model": {"samples": 200}, "exp": {}}


def _movable():  # noqa: ANN202
    """Every swept assumption (the printed kappas included) and every stated value with a what-if range."""
    return {a.name: a for a in [*assumptions(printing_precision=True), *stated_values()]}


def _moved(names: set[str]) -> dict[str, float]:
    """Each of ``names`` at 80 % of its plausible range (the printed kappas within their printing precision, the
    stated values within their what-if range)."""
    table = _movable()
    return {n: float(table[n].value_at(0.8)) for n in sorted(names)}


def _same(a, b) -> bool:  # noqa: ANN001
    if a.verdict != b.verdict:
        return False
    if a.margin is None or b.margin is None:
        return a.margin is b.margin
    return a.margin == b.margin or math.isclose(a.margin, b.margin, rel_tol=1e-12, abs_tol=1e-300)


def undeclared(part, settings) -> list[str]:  # noqa: ANN001
    """The claims of ``part`` whose judgement moves when what they do not declare moves."""
    swept = set(_movable())
    kappas = {n for n in swept if n.startswith("model.kappa")} if part.kappas else set()
    base = part.judge(Inputs(), seed=0, **settings)
    bad = []
    # everything the part does not declare, moved at once
    elsewhere = part.judge(Inputs(_moved(swept - set(part.inputs) - kappas)), seed=0, **settings)
    bad += [cid for cid in part.swept_ids if not _same(base[cid], elsewhere[cid])]
    # and for each claim what its own part reads but it does not
    for spec in part.claims:
        others = set(part.inputs) - set(spec.reads)
        if spec.id in part.swept_ids and others:
            j = part.judge(Inputs(_moved(others)), seed=0, **settings)[spec.id]
            bad += [] if _same(base[spec.id], j) else [spec.id]
    return sorted(set(bad))


@pytest.mark.parametrize("name", ["model", "sim", "stab", "exp"])
def test_moving_what_a_claim_does_not_declare_leaves_its_margin(name: str) -> None:
    assert undeclared(parts()[name], SETTINGS[name]) == []


def _beta0(inputs, robot=None, *, seed=0):  # noqa: ANN001, ANN202
    return inputs.gains("asc").beta0


def test_the_check_objects_to_a_claim_that_reads_what_it_does_not_declare() -> None:
    from assc_verify.claims import CONFIRMED, ClaimSpec, Judgement, Part

    def rule(ev, rules):  # noqa: ANN001, ANN202
        return Judgement(CONFIRMED, 1.0 - ev)

    honest = Part("toy", "t", (ClaimSpec("toy.x", "q", "w", ("asc.beta0",), rule),), _beta0)
    hidden = Part("toy", "t", (ClaimSpec("toy.x", "q", "w", ("assc.F",), rule),), _beta0)
    assert undeclared(honest, {}) == [] and undeclared(hidden, {}) == ["toy.x"]
