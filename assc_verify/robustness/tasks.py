"""One task of a sweep: a claim group judged at one point of the design, its key (a hash of its inputs and
the library's version), its evaluation in a worker, and its stored result, verified before it is used again."""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from assc_verify.claims.assumptions import Inputs
from assc_verify.claims.core import NOT_CHECKABLE, VERDICTS
from assc_verify.errors import AsscError, InfeasibleError


def _version() -> str:
    from assc_verify import __version__

    return __version__


def task_key(group: str, values: Mapping[str, float], seed: int, settings: Mapping[str, Any]) -> str:
    """Content hash of a task's inputs and the library's version (the name of its stored result)."""
    blob = json.dumps(
        {
            "group": group,
            "values": {k: repr(float(v)) for k, v in sorted(values.items())},
            "seed": seed,
            "settings": {k: repr(v) for k, v in sorted(settings.items())},
            "version": _version(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def evaluate(
    judge: Callable[..., Any],
    values: Mapping[str, float],
    seed: int,
    settings: Mapping[str, Any],
    claim_ids: Sequence[str] = (),
) -> dict:
    """One task: the claims ``judge`` gives at these values (``Part.judge``: claim id -> Judgement), as verdicts
    and margins of ``claim_ids`` (runs in a worker).

    Values that no rigid body realises (:class:`~assc_verify.errors.InfeasibleError`, e.g. printed kappas
    moved past the feasibility boundary) are a finding about the point, not an error of the sweep: each of
    ``claim_ids`` is "not checkable" there, and the result says why under ``infeasible``.
    """
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        # A Dask worker's own threads draw from the global `random` (heartbeat jitter) while hypothesis
        # builds an example, which hypothesis takes for a strategy using `random`; the searches do not.
        warnings.filterwarnings("ignore", message="Do not use the `random` module inside strategies")
        try:
            judgements = judge(Inputs(dict(values)), seed=seed, **dict(settings))
        except InfeasibleError as exc:
            if not claim_ids:
                raise
            return {
                "claims": {cid: {"verdict": NOT_CHECKABLE, "margin": None} for cid in claim_ids},
                "wall_s": time.perf_counter() - t0,
                "infeasible": str(exc),
            }
    missing = [cid for cid in claim_ids if cid not in judgements]
    if missing:  # a judge that said its evidence does not bear on the claim: no verdict at this point
        from assc_verify.errors import UserModelError

        at = f"the point {dict(values)}" if values else "the defaults"
        raise UserModelError(
            missing[0], f"its judge gave no verdict (None) at {at}: a claim the sweep re-judges needs one at every "
            "point", "claim",
        )  # fmt: skip
    return {
        "claims": {
            cid: {"verdict": j.verdict, "margin": None if j.margin is None else float(j.margin)}
            for cid, j in judgements.items()
            if not claim_ids or cid in claim_ids
        },
        "wall_s": time.perf_counter() - t0,
    }


def warm_up(group_names: Sequence[str]) -> float:
    """Load the compiled closed loops in this process, so that compilation stays out of the tasks' timing."""
    t0 = time.perf_counter()
    if "sim" in group_names:
        from assc_verify.claims.assumptions import Inputs
        from assc_verify.simulation import Scenario
        from assc_verify.simulation.run import simulate

        for name in ("assc", "asc"):
            simulate(name, Scenario(duration=0.02, convergence_time=0.01, load_time=0.01), robot=Inputs().robot())
    return time.perf_counter() - t0


class StoredResultWarning(UserWarning):
    """A stored task result failed its check (schema or checksum) and was computed again."""


def _digest(key: str, result: dict) -> str:
    """The checksum a stored result carries: SHA-256 of its task key and its content (canonical JSON)."""
    return hashlib.sha256(json.dumps({"key": key, "result": result}, sort_keys=True).encode()).hexdigest()


def store_result(path: Path, key: str, result: dict) -> None:
    """Keep a task's result on disk (atomically); where it cannot be (a folder squats its name, the disk is
    full), the sweep goes on with the result in memory and says so once per file."""
    tmp = path.with_suffix(".tmp")
    record = {"key": key, "sha256": _digest(key, result), "result": result}
    try:
        tmp.write_text(json.dumps(record, sort_keys=True), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        warnings.warn(
            f"the result of task {key} cannot be stored ({exc.strerror or exc}); it is used without being kept",
            StoredResultWarning,
            stacklevel=2,
        )


def check_result(result: Any, claim_ids: Sequence[str]) -> str | None:
    """Why a task result does not have the shape :func:`evaluate` gives its group (None if it does)."""
    if not isinstance(result, dict) or not {"claims", "wall_s"} <= set(result) <= {"claims", "wall_s", "infeasible"}:
        return "not a task result (expected the keys claims and wall_s)"
    if not isinstance(result.get("infeasible", ""), str):
        return "its infeasibility note is not text"
    wall = result["wall_s"]
    if isinstance(wall, bool) or not isinstance(wall, (int, float)) or not math.isfinite(wall) or wall < 0:
        return f"wall_s is {wall!r}, not a time in seconds"
    claims = result["claims"]
    if not isinstance(claims, dict) or set(claims) != set(claim_ids):
        return "its claims are not the group's claims"
    for cid, c in claims.items():
        if not isinstance(c, dict) or set(c) != {"verdict", "margin"} or c["verdict"] not in VERDICTS:
            return f"claim {cid} has no known verdict"
        m = c["margin"]
        if m is not None and (isinstance(m, bool) or not isinstance(m, (int, float)) or not math.isfinite(m)):
            return f"claim {cid}'s margin is {m!r}, not a finite number"
    return None


_FLIP_KEYS = {"assumption": str, "value": float, "inside_range": bool, "direction": str, "verdict": str,
              "default": float}  # fmt: skip


def _check_flip_points(cid: str, flips: Any) -> str | None:
    """Why a claim's flip points are not the list :meth:`~assc_verify.robustness.flips.FlipPoint.to_dict` wrote
    (None where they are, or were not searched)."""
    if flips is None:
        return None
    if not isinstance(flips, list):
        return f"claim {cid}'s flip points are {type(flips).__name__}, not a list"
    for k, f in enumerate(flips):
        if not isinstance(f, dict) or not set(_FLIP_KEYS) <= set(f):
            missing = sorted(set(_FLIP_KEYS) - set(f)) if isinstance(f, dict) else list(_FLIP_KEYS)
            return f"claim {cid}'s flip point {k} has no {', '.join(missing)}"
        for key, kind in _FLIP_KEYS.items():
            v = f[key]
            if kind is float:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    return f"claim {cid}'s flip point {k} has {key} {v!r}, not a finite number"
            elif not isinstance(v, kind):
                return f"claim {cid}'s flip point {k} has {key} {v!r}, not a {kind.__name__}"
        if f["direction"] not in ("up", "down") or f["verdict"] not in (*VERDICTS, ""):
            return f"claim {cid}'s flip point {k} has direction {f['direction']!r} or verdict {f['verdict']!r}"
    return None


def check_sweep_json(data: Any) -> str | None:
    """Why a ``robustness.json`` is not one :meth:`SweepResult.to_dict` wrote, in what the report reads of it
    (None if it is): the design's method, samples, seed and assumptions, and per claim its id, group,
    default verdict, shares, robustness, summary and figure (a file name in the sweep's folder, or null)."""
    if (
        not isinstance(data, dict)
        or not isinstance(data.get("design"), dict)
        or not isinstance(data.get("claims"), list)
    ):
        return "not the output of 'assc-verify robustness' (no design and claims)"
    from assc_verify.claims.registry import parts
    from assc_verify.robustness.design import METHODS

    d = data["design"]
    if not isinstance(d.get("method"), str) or not isinstance(d.get("assumptions"), list):
        return "its design has no method or assumptions"
    if d["method"] not in METHODS:
        return f"its design's method {d['method']!r} is not one of {', '.join(METHODS)}"
    for k in ("samples", "seed"):
        if isinstance(d.get(k), bool) or not isinstance(d.get(k), int) or d[k] < 0:
            return f"its design's {k} is {d.get(k)!r}, not a whole number"
    if d["samples"] < 1:
        return "its design has no point (samples 0)"
    known = {cid for p in parts().values() for cid in p.claim_ids}
    seen: set[str] = set()
    for i, c in enumerate(data["claims"]):
        if not isinstance(c, dict):
            return f"claims[{i}] is {c!r}, not a claim"
        if not isinstance(c.get("id"), str) or not isinstance(c.get("group"), str):
            return f"claims[{i}] has no id or group"
        if c["id"] not in known:
            return f"claim {c['id']!r} is not a claim of the library (or of a --part given with the command)"
        if c["id"] in seen:
            return f"claim {c['id']} is listed twice"
        seen.add(c["id"])
        if c.get("default_verdict") not in VERDICTS:
            return f"claim {c['id']}'s default verdict {c.get('default_verdict')!r} is not a verdict"
        if not isinstance(c.get("robust"), bool) or not isinstance(c.get("summary"), str):
            return f"claim {c['id']} has no robust flag or summary"
        shares = c.get("shares")
        if not isinstance(shares, dict) or any(
            k not in VERDICTS or isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v <= 1
            for k, v in shares.items()
        ):
            return f"claim {c['id']}'s shares are not fractions of verdicts"
        if abs(sum(shares.values()) - 1.0) > 1e-9:
            return f"claim {c['id']}'s shares add up to {sum(shares.values()):.6g}, not 1"
        if c["robust"] != (shares.get(c["default_verdict"], 0.0) == 1.0):
            return (
                f"claim {c['id']} is said {'robust' if c['robust'] else 'fragile'} but "
                f"{shares.get(c['default_verdict'], 0.0):.0%} of its points give its default verdict"
            )
        points = c.get("points", d["samples"])
        if isinstance(points, bool) or not isinstance(points, int) or points < 1:
            return f"claim {c['id']}'s points are {points!r}, not a whole number >= 1"
        why = _check_flip_points(c["id"], c.get("flip_points"))
        if why is not None:
            return why
        fig = c.get("figure")
        if fig is not None and (not isinstance(fig, str) or Path(fig).name != fig or fig.startswith(".")):
            return f"claim {c['id']}'s figure {fig!r} is not a file name in the sweep's folder"
    return None


def load_stored(path: Path, key: str, claim_ids: Sequence[str]) -> tuple[dict | None, str | None]:
    """A stored task result, verified before use: (result, None), or (None, why it was refused).

    A file is used only if it is a regular UTF-8 JSON file holding this task's key, a result of the group's
    shape (:func:`check_result`) and the checksum of both (:func:`_digest`); anything else (a torn or edited
    file, another task's result, a result of another version's shape) is refused and the task computed again.
    """
    from assc_verify.files import read_user_text

    try:
        record = json.loads(read_user_text(path, "points"))
    except (AsscError, json.JSONDecodeError, RecursionError) as exc:
        return None, f"unreadable ({exc.__class__.__name__})"
    if not isinstance(record, dict) or set(record) != {"key", "sha256", "result"}:
        return None, "not a stored task result"
    if record["key"] != key:
        return None, "stored under another task's key"
    why = check_result(record["result"], claim_ids)
    if why is not None:
        return None, why
    if record["sha256"] != _digest(key, record["result"]):
        return None, "its checksum does not match its content (edited or corrupted)"
    return record["result"], None
