"""The evidence sentences of the claims table, rendered from each part's Evidence: one module per part of the
paper, each with ``SENTENCES`` (claim id -> ``sentence(evidence, rules) -> str``).

A claim of the user's own (a part registered with :func:`assc_verify.claims.register_part`) has no sentence
here; its evidence is then rendered field by field (:func:`fields_sentence`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

from assc_verify.claims.core import NOT_CHECKABLE, Claim, Judgement, Part, judged
from assc_verify.claims.rules import ClaimRules
from assc_verify.report.sentences import (
    embedded,
    experiment,
    model,
    parameters,
    simulation,
    stability,
    trajectory,
)

SENTENCES: dict[str, Callable[[Any, ClaimRules], str]] = {
    **model.SENTENCES,
    **parameters.SENTENCES,
    **trajectory.SENTENCES,
    **simulation.SENTENCES,
    **stability.SENTENCES,
    **experiment.SENTENCES,
    **embedded.SENTENCES,
}


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(_value(x) for x in v) + ")"
    return str(v)


def fields_sentence(evidence: Any, reads: tuple[str, ...] = ()) -> str:
    """An Evidence rendered field by field (``name = value; ...``), for a claim without a sentence of its own."""
    if dataclasses.is_dataclass(evidence) and not isinstance(evidence, type):
        items = {f.name: getattr(evidence, f.name) for f in dataclasses.fields(evidence)}
    elif isinstance(evidence, Mapping):
        items = dict(evidence)
    else:
        items = {"evidence": evidence}
    text = "; ".join(f"{k} = {_value(v)}" for k, v in items.items()) + "."
    return text + (f" Reads {', '.join(reads)}." if reads else "")


def sentence_for(cid: str) -> Callable[[Any, ClaimRules], str] | None:
    """The sentence of a claim id, or None."""
    return SENTENCES.get(cid)


MARGIN_UNITS: dict[str, str] = {**simulation.MARGIN_UNITS, **experiment.MARGIN_UNITS, **stability.MARGIN_UNITS}


def spread(cid: str, j: Judgement) -> str:
    """A judgement's margin with its 95 % interval over the seeds, and whether it is significant ("" for a rule
    that takes no interval)."""
    if j.margin is None or j.interval is None:
        return ""
    lo, hi = j.interval
    unit = MARGIN_UNITS.get(cid, "")
    text = f" Margin {j.margin:.3g}{unit}, 95 % interval over the seeds [{lo:.3g}, {hi:.3g}] (bootstrap)"
    return text + (
        ": not significant, the difference is inside the seeds' spread." if j.verdict == NOT_CHECKABLE else "."
    )


def render(
    part: Part, evidence: Any, rules: ClaimRules | None = None, figures: Mapping[str, str] | None = None
) -> list[Claim]:
    """The claims table's rows of a part: each claim judged on the part's Evidence (its declared rule) and its
    evidence sentence rendered from the same Evidence, with the margin's interval over the seeds where the rule
    gives one."""
    rules = ClaimRules() if rules is None else rules
    judgements = part.judge_all(evidence, rules)
    rows = []
    for spec in part.claims:
        if spec.id not in judgements:
            continue
        fn = sentence_for(spec.id)
        text = fn(evidence, rules) if fn is not None else fields_sentence(evidence, spec.reads)
        j = judgements[spec.id]
        rows.append(judged(spec, j, text + spread(spec.id, j), figures))
    return rows
