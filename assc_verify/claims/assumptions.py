"""Every assumed value, with its plausible range, and the bundles a set of values stands for.

An assumption is named ``<bundle>.<field>``: ``asc.beta0`` is the ``beta0`` field of ASC's gains,
``scenario.convergence_time`` a field of :class:`~assc_verify.simulation.Scenario`.  The ranges are
read from the fields' metadata (:class:`assc_verify.params.Plausible`), where each value is declared,
so the list here cannot drift from the values the computations use.

:func:`assumptions` lists them; :class:`Inputs` turns a mapping of names to values into the parameter
bundles (a scenario, a controller, a stability domain, ...) that the claim functions take.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from assc_verify._check import real_number
from assc_verify.errors import OptionError
from assc_verify.params import Bundle, Plausible, printed_precision, registered_bundles

DECLARING_MODULES = (
    "assc_verify.robots.scorbot.params",
    "assc_verify.simulation.scenario",
    "assc_verify.control.laws",
    "assc_verify.stability.constants",
    "assc_verify.robots.scorbot.envelope",
    "assc_verify.claims.rules",
    "assc_verify.experiment.hardware",
)
"""The modules that declare the bundles the paper's claims read (each registers its own, beside its class)."""


def bundles(*, table: bool | None = None, assumptions: bool | None = None) -> list[Bundle]:
    """The parameter bundles of the paper's claims, from the one registry (:func:`assc_verify.params.
    registered_bundles`), in rank order: the assumptions list, the report's parameter table and the robustness
    ranges all read them here."""
    for module in DECLARING_MODULES:
        importlib.import_module(module)
    return registered_bundles(table=table, assumptions=assumptions)


def _bundles(*, every: bool = False) -> dict[str, Any]:
    """Prefix -> the frozen dataclass of each bundle whose assumed fields are assumptions (``every``: of every
    bundle, the experiment's digital loop included, whose stated values the flip-point search may move)."""
    return {b.prefix: b.cls for b in bundles(assumptions=None if every else True)}


@dataclass(frozen=True)
class Assumption:
    """One value the sweep may vary.

    Attributes:
        name: ``<bundle>.<field>``.
        default: the value the report uses, in ``unit``.
        low, high, scale: the plausible range (``scale`` ``"linear"`` or ``"log"``).
        reason: why that range.
        unit: the field's unit.
        provenance: ``"assumed"``, or ``"paper"`` for a printed value given its printing precision.
        swept: False for a numerical setting, which keeps its default in a sweep.
        description: what the value is.
    """

    name: str
    default: float
    low: float
    high: float
    scale: str
    reason: str
    unit: str
    provenance: str
    swept: bool = True
    description: str = ""

    def __post_init__(self) -> None:
        Plausible(self.low, self.high, self.scale, self.reason).check(self.name, self.default)

    def value_at(self, u: Any) -> Any:
        """The value at position ``u`` in [0, 1] of the range (array or scalar), on the range's scale."""
        u = np.asarray(u, dtype=float)
        if self.scale == "log":
            return np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        return self.low + u * (self.high - self.low)

    def with_range(self, low: float, high: float, scale: str | None = None) -> Assumption:
        """The same assumption over another range; refused if the range excludes the default."""
        return dataclasses.replace(self, low=float(low), high=float(high), scale=scale or self.scale)

    def to_dict(self) -> dict[str, Any]:
        """The assumption as results.json writes it: name, range, scale, default, unit, provenance and reason."""
        return {
            "name": self.name,
            "low": self.low,
            "high": self.high,
            "scale": self.scale,
            "default": self.default,
            "unit": self.unit,
            "provenance": self.provenance,
            "reason": self.reason,
        }


def assumptions(*, printing_precision: bool = False, include_numerical: bool = False) -> list[Assumption]:
    """Every assumed value with its range, in declaration order.

    Args:
        printing_precision: also list the paper's printed kappa1..kappa13, each over plus or minus half a
            unit of its last printed digit (0.006 -> [0.0055, 0.0065]).
        include_numerical: also list numerical settings (RK4 step, sample counts), which a sweep leaves
            at their defaults.
    """
    out = []
    for prefix, cls in _bundles().items():
        instance = cls()
        for f in dataclasses.fields(cls):
            meta = f.metadata
            if "unit" not in meta:
                continue
            value = float(getattr(instance, f.name))
            pl: Plausible | None = meta.get("plausible")
            if meta["provenance"] == "assumed" and pl is not None:
                if not pl.swept and not include_numerical:
                    continue
                out.append(
                    Assumption(
                        f"{prefix}.{f.name}",
                        value,
                        pl.low,
                        pl.high,
                        pl.scale,
                        pl.reason,
                        meta["unit"],
                        "assumed",
                        pl.swept,
                        meta["doc"],
                    )
                )
            elif printing_precision and prefix == "model" and f.name.startswith("kappa"):
                lo, hi = printed_precision(value)
                out.append(
                    Assumption(
                        f"{prefix}.{f.name}",
                        value,
                        lo,
                        hi,
                        "linear",
                        "printing precision: half a unit of the last printed digit",
                        meta["unit"],
                        "paper",
                        True,
                        meta["doc"],
                    )
                )
    return out


def assumption_table(*, printing_precision: bool = False) -> dict[str, Assumption]:
    """:func:`assumptions` keyed by name, numerical settings included."""
    return {a.name: a for a in assumptions(printing_precision=printing_precision, include_numerical=True)}


def stated_values() -> list[Assumption]:
    """The values the paper states that carry a what-if range (``param_field(..., what_if=...)``): the control
    period, the gear ratio, ASSC's gain K and switching gain K2.

    They are not assumptions (``provenance`` ``"paper"``, never swept): the flip-point search moves them over
    their what-if range, and on beyond it, to say what it would take for a claim to flip
    (:mod:`assc_verify.robustness.flips`).  :class:`Inputs` accepts them like assumptions.
    """
    out = []
    for prefix, cls in _bundles(every=True).items():
        instance = cls()
        for f in dataclasses.fields(cls):
            wi: Plausible | None = f.metadata.get("what_if")
            if wi is None:
                continue
            out.append(
                Assumption(
                    f"{prefix}.{f.name}",
                    float(getattr(instance, f.name)),
                    wi.low,
                    wi.high,
                    wi.scale,
                    wi.reason,
                    f.metadata["unit"],
                    "paper",
                    False,
                    f.metadata["doc"],
                )
            )
    return out


def value_table() -> dict[str, Assumption]:
    """Every value an :class:`Inputs` may set: the assumptions (numerical settings and the printed kappas
    included) and the stated values with a what-if range."""
    return {**assumption_table(printing_precision=True), **{a.name: a for a in stated_values()}}


@dataclass(frozen=True)
class Inputs:
    """A set of assumed values (name -> value); every other value is the default.

    The accessors build the bundles the computations take, validated as usual.
    """

    values: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        known = value_table()
        clean = {}
        for name, v in dict(self.values).items():
            if name not in known:
                raise OptionError("assumption", name, f"unknown; known: {', '.join(sorted(known))}")
            clean[name] = real_number(name, v)  # finite, or a typed error naming it
        object.__setattr__(self, "values", dict(sorted(clean.items())))

    def _bundle(self, prefix: str, **extra: Any) -> Any:
        cls = _bundles(every=True)[prefix]
        changes = {k.split(".", 1)[1]: v for k, v in self.values.items() if k.split(".", 1)[0] == prefix}
        if "samples" in changes or "points" in changes:  # counts are integers
            for k in ("samples", "points"):
                if k in changes:
                    changes[k] = int(round(changes[k]))
        return cls(**{**changes, **extra})

    def paper(self) -> Any:
        """The ``model`` bundle: eq. (18)'s parameter table."""
        return self._bundle("model")

    def robot(self) -> Any:
        """The robot the paper's claims are judged on at these values: the paper's Scorbot-ER (its plug-in's
        factory), with eq. (18)'s table moved where a ``model.*`` value is (the library's shared robot otherwise,
        built once per process)."""
        from assc_verify.robots.scorbot.robot import scorbot

        moved = any(k.startswith("model.") for k in self.values)
        return scorbot(params=self.paper()) if moved else scorbot()

    def joint_limits(self) -> Any:
        """The joint limits these values give (the ``joint_limits`` bundle)."""
        return self._bundle("joint_limits")

    def realisation(self) -> Any:
        """The closed form's realisation these values give (the ``realisation`` bundle)."""
        return self._bundle("realisation")

    def scenario(self, **extra: Any) -> Any:
        """The simulation scenario these values give, ``extra`` overriding its fields."""
        return self._bundle("scenario", **extra)

    def gains(self, controller: str) -> Any:
        """The gains of ``controller`` (a built-in law's name) these values give."""
        return self._bundle(controller)

    def controller(self, name: str) -> Any:
        """The built-in law ``name`` with the gains these values give."""
        from assc_verify.control import make_controller

        return make_controller(name, gains=self.gains(name))

    def domain(self) -> Any:
        """The certified bounds' domain these values give (the ``domain`` bundle)."""
        return self._bundle("domain")

    def envelope(self) -> Any:
        """The parameter audit's physical envelope these values give (the ``envelope`` bundle)."""
        return self._bundle("envelope")

    def rules(self) -> Any:
        """The fuzzy rule base these values give (the ``rules`` bundle)."""
        return self._bundle("rules")

    def hardware(self) -> Any:
        """The emulated rig's hardware these values give (the ``hardware`` bundle)."""
        return self._bundle("hardware")

    def experiment(self, **extra: Any) -> Any:
        """The emulated experiment's setup these values give, ``extra`` overriding its fields."""
        return self._bundle("experiment", **extra)

    def loop(self) -> Any:
        """The experiment's digital loop (its period is a stated value)."""
        return self._bundle("loop")

    def to_dict(self) -> dict[str, float]:
        """Assumption name -> value, as results.json writes them."""
        return dict(self.values)


def resolve(names: Iterable[str], *, printing_precision: bool = False) -> list[Assumption]:
    """The assumptions of these names (refusing unknown ones), in the order given."""
    table = assumption_table(printing_precision=printing_precision)
    out = []
    for n in names:
        if n not in table:
            raise OptionError("assumption", n, f"unknown; known: {', '.join(sorted(table))}")
        out.append(table[n])
    return out
