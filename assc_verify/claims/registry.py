"""Every part of the paper and its claims: the library's (one module per part) and the user's own.

:func:`parts` lists them in the report's order; :func:`register_part` adds a part of the user's own claims,
which the robustness sweep (``assc-verify robustness --claims``), the report (a section of its own, its rows in
the claims table and in ``results.json``) and ``assc-verify claims`` then pick up.
"""

from __future__ import annotations

import fnmatch
import importlib
from collections.abc import Sequence

from assc_verify.claims.core import ClaimSpec, Part
from assc_verify.errors import ArgumentTypeError, OptionError

BUILTIN = ("model", "parameters", "trajectory", "simulation", "stability", "experiment", "embedded")
"""The modules of ``assc_verify.claims`` that declare the paper's parts, in the report's order."""

_EXTRA: dict[str, Part] = {}


def builtin_parts() -> dict[str, Part]:
    """The library's parts: part name -> :class:`Part`."""
    out = {}
    for mod in BUILTIN:
        part = importlib.import_module(f"assc_verify.claims.{mod}").PART
        out[part.name] = part
    return out


def parts() -> dict[str, Part]:
    """Every part: the library's, then the registered ones."""
    return {**builtin_parts(), **_EXTRA}


def user_parts() -> dict[str, Part]:
    """The registered parts only."""
    return dict(_EXTRA)


def register_part(part: Part) -> None:
    """Add (or replace) a part of the user's own claims.

    Raises:
        ArgumentTypeError: not a :class:`Part`.
        OptionError: the name of one of the library's parts, or a claim id outside the part's prefix (so that
            no two parts declare one id).
    """
    if not isinstance(part, Part):
        raise ArgumentTypeError("part", part, "a Part")
    builtin = builtin_parts()
    if part.name in builtin:
        raise OptionError("part", part.name, "is one of the library's parts")
    for cid in part.claim_ids:
        if not cid.startswith(part.name + "."):
            raise OptionError("claim", cid, f"the claims of the part {part.name} have ids '{part.name}.<name>'")
    from assc_verify.claims.assumptions import value_table

    known = value_table()
    for c in part.claims:
        unknown = [r for r in c.reads if r not in known]
        if unknown:
            near = sorted(k for k in known if k.split(".")[0] in {u.split(".")[0] for u in unknown})
            raise OptionError(
                "part", part.name, f"its claim {c.id} reads {', '.join(unknown)}, which is no assumed or stated "
                f"value; " + (f"of that group: {', '.join(near)}" if near else "assc-verify claims lists them")
            )  # fmt: skip
    _EXTRA[part.name] = part


def unregister_part(name: str) -> None:
    """Forget the part registered as ``name`` (nothing where none is)."""
    _EXTRA.pop(name, None)


def spec(cid: str) -> ClaimSpec:
    """The declaration of a claim of the paper (or of a registered part).

    Raises:
        OptionError: no such claim.
    """
    for p in parts().values():
        for c in p.claims:
            if c.id == cid:
                return c
    known = ", ".join(c for p in parts().values() for c in p.claim_ids)
    raise OptionError("claim", cid, f"is not a declared claim; known: {known}")


def select(patterns: str | Sequence[str] | None) -> dict[str, tuple[Part, tuple[str, ...]]]:
    """The parts the sweep evaluates and, for each, the selected claim ids (of those it re-judges).

    Args:
        patterns: comma-separated shell patterns on claim ids (``sim.*``, ``model.property1_*``); None or
            ``"*"`` selects every claim.

    Raises:
        OptionError: a pattern that matches no claim.
    """
    if patterns is None:
        pats = ["*"]
    elif isinstance(patterns, str):
        pats = [p.strip() for p in patterns.split(",") if p.strip()]
    else:
        pats = list(patterns)
    if not pats:
        raise OptionError("claims", patterns, "no pattern given")
    out: dict[str, tuple[Part, tuple[str, ...]]] = {}
    every = {cid for p in parts().values() for cid in p.swept_ids}
    for pat in pats:
        if not isinstance(pat, str) or not fnmatch.filter(every, pat):
            raise OptionError("claims", pat, f"matches no claim that can be swept; known: {', '.join(sorted(every))}")
    for p in parts().values():
        ids = tuple(c for c in p.swept_ids if any(fnmatch.fnmatchcase(c, pat) for pat in pats))
        if ids:
            out[p.name] = (p, ids)
    return out


def load_part(spec: str) -> Part:
    """Register the :class:`Part` named in ``MODULE.py:NAME`` (the module imported from its own folder, as a
    closed form of ``--model`` is) and return it.

    Raises:
        UserModelError: no such file, a module that does not import, no Part of that name.
        OptionError: a part the registry refuses (:func:`register_part`).
    """
    from assc_verify.dynamics.user import load_user_attribute

    module, part = load_user_attribute(spec, "Part", lambda v: isinstance(v, Part))
    register_part(part)
    import sys

    import cloudpickle

    # the module was imported from its file, under a name other processes cannot import: the sweep's Dask
    # workers receive its functions by value
    sys.modules[module.__name__] = module
    cloudpickle.register_pickle_by_value(module)
    return part
