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

from assc_verify.claims.core import Claim, Part, judged
from assc_verify.claims.rules import ClaimRules
from assc_verify.report.sentences import (
    beyond,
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
    **beyond.SENTENCES,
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
    """The sentence of a claim id (``beyond.<robot>.<claim>`` by its ``beyond.*.<claim>`` key), or None."""
    if cid in SENTENCES:
        return SENTENCES[cid]
    if cid.startswith("beyond."):
        return SENTENCES.get("beyond.*." + cid.rsplit(".", 1)[-1])
    return None


def render(
    part: Part, evidence: Any, rules: ClaimRules | None = None, figures: Mapping[str, str] | None = None
) -> list[Claim]:
    """The claims table's rows of a part: each claim judged on the part's Evidence (its declared rule) and its
    evidence sentence rendered from the same Evidence."""
    rules = ClaimRules() if rules is None else rules
    judgements = part.judge_all(evidence, rules)
    rows = []
    for spec in part.claims:
        if spec.id not in judgements:
            continue
        fn = sentence_for(spec.id)
        text = fn(evidence, rules) if fn is not None else fields_sentence(evidence, spec.reads)
        rows.append(judged(spec, judgements[spec.id], text, figures))
    return rows
