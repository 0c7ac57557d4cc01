"""What a claim of the paper is to the library: its declaration (:class:`ClaimSpec`), the part of the paper it
belongs to (:class:`Part`), the verdict its rule gives (:class:`Judgement`) and the judged row the report shows
(:class:`Claim`).

A claim is declared once, in the module of its part of the paper (``assc_verify.claims.simulation`` and so
on): its id, a short quote, where the quote is, the assumptions its evidence and rule read, the figure that
supports it, and ``judge(evidence, rules) -> Judgement``.  The part measures the evidence of all its claims in
one computation, ``evidence(inputs, robot) -> Evidence``, a frozen dataclass of numbers.  The robustness sweep,
the report, the notebooks and the Python API call these same two functions; the report then renders the
evidence sentence from the Evidence (``assc_verify.report.sentences``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

# the rules' interval over the seeds, re-exported for the parts' rules
from assc_verify.spread import SEED_RESAMPLES as SEED_RESAMPLES
from assc_verify.spread import seed_interval as seed_interval

CONFIRMED = "confirmed"
REFUTED = "refuted"
NOT_CHECKABLE = "not checkable"
VERDICTS = (CONFIRMED, REFUTED, NOT_CHECKABLE)
SEARCHED = "(Searched, not certified: random states, hypothesis and local optimisation, or simulations.)"
"""What the evidence of a claim whose numbers no certificate backs says about them."""


def yes_no(b: bool) -> str:
    """'yes' or 'no', as the evidence sentences say it."""
    return "yes" if b else "no"


@dataclass(frozen=True)
class Judgement:
    """The verdict a claim's rule gives its evidence.

    Attributes:
        verdict: one of :data:`VERDICTS`.
        margin: how far the deciding number lies from its threshold, in the rule's own unit or as a ratio
            (positive: the confirmed side), or None where the rule is not a threshold.
        interval: the margin's 95 % interval over the disturbance seeds where the rule compares numbers measured
            on several seeds (:func:`significant`), else None.
    """

    verdict: str
    margin: float | None = None
    interval: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        from assc_verify.errors import OptionError

        if self.verdict not in VERDICTS:
            raise OptionError("verdict", self.verdict, f"must be one of {', '.join(VERDICTS)}")
        m = self.margin
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float)) or math.isnan(m)):
            raise OptionError("margin", m, "must be a number (or None where the rule is not a threshold)")


@dataclass(frozen=True)
class ClaimSpec:
    """One claim of the paper, declared.

    Attributes:
        id: stable identifier, e.g. ``"sim.assc_tracks_better"`` (the report's, the sweep's and the JSON's).
        quote: a short quote of the paper.
        where: section or equation.
        reads: the assumptions (``bundle.field`` names of :func:`assc_verify.claims.assumptions.assumptions`,
            including the rule thresholds ``rules.*``) that the claim's evidence and rule depend on.
        judge: ``judge(evidence, rules) -> Judgement``: the claim's rule, a pure function of its part's
            Evidence and the rule thresholds (:class:`~assc_verify.claims.rules.ClaimRules`).
        figure: the key of the supporting figure among the figures the report draws for the part, or None.
        swept: False for a claim the robustness sweep does not re-judge (its evidence is not part of the
            sweep's smaller computation).

    A judge may return None for evidence that does not bear on the claim (the sampled-data limit was not
    computed): the claim is then left out of the part's judgements, as a row the report does not show.
    """

    id: str
    quote: str
    where: str
    reads: tuple[str, ...]
    judge: Callable[[Any, Any], Judgement | None]
    figure: str | None = None
    swept: bool = True

    def __post_init__(self) -> None:
        from assc_verify.errors import OptionError

        if not isinstance(self.id, str) or "." not in self.id or self.id != self.id.strip() or " " in self.id:
            raise OptionError("id", self.id, "must be 'part.name' without spaces")
        for name in ("quote", "where"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name).strip():
                raise OptionError(name, getattr(self, name), f"the claim {self.id} needs a {name}")
        if isinstance(self.reads, str) or not all(isinstance(r, str) for r in self.reads):
            raise OptionError("reads", self.reads, f"the claim {self.id} reads a tuple of assumption names")
        if not callable(self.judge):
            raise OptionError("judge", self.judge, f"the claim {self.id} needs judge(evidence, rules)")


@dataclass(frozen=True)
class Part:
    """One part of the paper: the claims judged from one computation.

    Attributes:
        name: the part's name, the prefix of its claims' ids (``sim``, ``model``, ``stab``).
        title: what the part checks, for the user.
        claims: its claims, in the order the report lists them.
        evidence: ``evidence(inputs, robot=None, *, seed=0, **settings) -> Evidence``: one computation that
            measures what every claim of the part reads; a module-level function, so that it can run in
            another process.  ``robot`` None is the robot the inputs describe (the paper's).
        settings: keyword arguments for ``evidence`` in a sweep (a smaller search, fewer seeds).
        sweepable: False for a part the sweep does not re-judge (its evidence reads no assumed value, or its
            computation is too long to repeat per design point).
        kappas: True when the evidence also reads the plant's printed kappas (swept with printing precision).
        cost: a rough cost of one evidence computation, for the user.
    """

    name: str
    title: str
    claims: tuple[ClaimSpec, ...]
    evidence: Callable[..., Any]
    settings: tuple[tuple[str, Any], ...] = ()
    sweepable: bool = True
    kappas: bool = False
    cost: str = ""

    def __post_init__(self) -> None:
        from assc_verify.errors import OptionError

        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise OptionError("name", self.name, "a part's name is an identifier (the prefix of its claims' ids)")
        if not self.claims or not all(isinstance(c, ClaimSpec) for c in self.claims):
            raise OptionError("claims", self.claims, f"the part {self.name} declares at least one ClaimSpec")
        ids = [c.id for c in self.claims]
        if len(set(ids)) != len(ids):
            raise OptionError("claims", ids, f"the part {self.name} declares a claim id twice")
        if not callable(self.evidence):
            raise OptionError("evidence", self.evidence, f"the part {self.name} needs evidence(inputs, robot)")

    @property
    def claim_ids(self) -> tuple[str, ...]:
        """The ids of the part's claims, in order."""
        return tuple(c.id for c in self.claims)

    @property
    def swept_ids(self) -> tuple[str, ...]:
        """The ids of the claims the sweep re-judges (none for a part that is not sweepable)."""
        return tuple(c.id for c in self.claims if c.swept) if self.sweepable else ()

    @property
    def inputs(self) -> tuple[str, ...]:
        """Every assumption some claim of the part reads, in declaration order."""
        return tuple(dict.fromkeys(r for c in self.claims for r in c.reads))

    @property
    def swept_inputs(self) -> tuple[str, ...]:
        """Every assumption some claim the sweep re-judges reads, in declaration order (the sweep's columns)."""
        swept = set(self.swept_ids)
        return tuple(dict.fromkeys(r for c in self.claims if c.id in swept for r in c.reads))

    def claim(self, cid: str) -> ClaimSpec:
        """The part's claim of id ``cid``; an OptionError naming it where the part has none."""
        for c in self.claims:
            if c.id == cid:
                return c
        from assc_verify.errors import OptionError

        raise OptionError("claim", cid, f"not a claim of the part {self.name}; its claims: {', '.join(self.claim_ids)}")

    def judge_all(self, evidence: Any, rules: Any = None, only: Sequence[str] | None = None) -> dict[str, Judgement]:
        """Every claim of the part (or those of ``only``) judged on one Evidence: claim id -> :class:`Judgement`
        (without the claims whose judge says the evidence does not bear on them)."""
        from assc_verify.claims.rules import ClaimRules

        rules = ClaimRules() if rules is None else rules
        out = {}
        for c in self.claims if only is None else [self.claim(cid) for cid in only]:
            j = self._users(functools.partial(c.judge, evidence, rules), f"the judge of {c.id}")
            if j is None:
                continue
            if not isinstance(j, Judgement):
                from assc_verify.errors import ArgumentTypeError

                raise ArgumentTypeError(f"{c.id}'s judge", j, "a Judgement")
            out[c.id] = j
        return out

    def judge(
        self, inputs: Any = None, *, seed: int = 0, only: Sequence[str] | None = None, **settings: Any
    ) -> dict[str, Judgement]:
        """The part's claims judged at these assumed values: the evidence, then each rule (what a sweep's task
        runs, a pure function of its arguments).

        ``only``: judge just these claims; an evidence function with a ``claims`` keyword then measures only what
        their rules read (the experiment's: no emulated runs for the loop's stability alone), which the
        flip-point search uses for one claim at a time.
        """
        import inspect

        from assc_verify.claims.assumptions import Inputs

        inputs = Inputs() if inputs is None else inputs
        if only is not None and "claims" in inspect.signature(self.evidence).parameters:
            settings = {**settings, "claims": tuple(only)}
        evidence = self._users(lambda: self.evidence(inputs, seed=seed, **settings), "its evidence")
        return self.judge_all(evidence, inputs.rules(), only)

    def _users(self, call: Callable[[], Any], what: str) -> Any:
        """``call()``; for a user's part (one not of the library), whatever it raises but a real signal is bad
        input naming the part (a user's code does not choose the exit: sys.exit and KeyboardInterrupt included),
        and ``evidence(inputs, robot=None, *, seed=0)`` is what the library calls."""
        if self.evidence.__module__.startswith("assc_verify."):
            return call()
        from assc_verify.dynamics.user import user_failure
        from assc_verify.errors import UserModelError

        try:
            return call()
        except BaseException as exc:  # noqa: BLE001 - the user's code: see the docstring and user_failure
            err = user_failure(self.name, what, exc, "part")
            if isinstance(exc, TypeError):
                hint = " (the library calls evidence(inputs, robot=None, *, seed=0))"
                err = UserModelError(self.name, err.reason + hint, "part")
            raise err from exc


@dataclass(frozen=True)
class Claim:
    """One claim of the paper, judged and rendered: a row of the report's claims table.

    Attributes:
        id: stable identifier, e.g. ``"model.property2"``.
        quote: a short quote of the paper.
        where: section or equation.
        verdict: one of :data:`VERDICTS`.
        evidence: what was computed, with numbers (the sentence rendered from the part's Evidence).
        figure: file name of the supporting figure (relative to the report), or None.
        margin: the :class:`Judgement`'s margin.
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
        """The claim as results.json writes it (every field)."""
        return asdict(self)


def significant(verdict: str, margin: float | None, interval: tuple[float, float] | None) -> Judgement:
    """The judgement of a rule that compares numbers measured over several seeds: its verdict where the margin's
    interval lies on one side of zero, and "not checkable" where it contains zero (the difference is inside the
    seeds' spread: not significant)."""
    if interval is not None and interval[0] <= 0.0 <= interval[1]:
        return Judgement(NOT_CHECKABLE, margin, interval)
    return Judgement(verdict, margin, interval)


def judged(spec: ClaimSpec, judgement: Judgement, sentence: str, figures: Mapping[str, str] | None = None) -> Claim:
    """The row of one claim: its declaration, its judgement, its evidence sentence and its figure's file."""
    fig = None if spec.figure is None else (figures or {}).get(spec.figure)
    return Claim(spec.id, spec.quote, spec.where, judgement.verdict, sentence, fig, judgement.margin)
