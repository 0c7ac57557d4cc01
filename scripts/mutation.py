#!/usr/bin/env python3
"""Mutation testing of the numerical core: does the test suite notice when the code is wrong?

Each module listed under ``[tool.assc-verify.mutation.modules]`` in pyproject.toml is mutated by
Cosmic Ray's operators (a number changed, ``+`` turned into ``-``, ``<`` into ``<=``, a condition
negated, ...), one mutant at a time, and the tests that exercise that module are run against it in
a fresh Python process.  A fresh process matters here: the test modules compile CasADi functions
at import time, so a runner that reuses one interpreter would test stale objects.

Cosmic Ray (a maintained mutation tool) generates the mutants and applies them; this script adds
what it lacks for this project: a table of which tests exercise which module, parallel workers on
separate copies of the repository (Cosmic Ray's local runner edits files in place, one at a time),
sampling N mutants per module for a quick run, and the score adjusted for the mutants judged
equivalent in ``tests/mutation/equivalent.toml``.

Usage:
    python scripts/mutation.py                          # every module, every mutant (hours)
    python scripts/mutation.py --module angle_map --sample 40 --workers 2
    python scripts/mutation.py --report                 # scores from what has run so far

Results are kept in ``.mutation/`` (one Cosmic Ray session per module), so a run can be
interrupted and resumed; a session starts again by itself when the module or its tests change,
and ``--fresh`` forces that.  Survivors are written to
``.mutation/<module>.survivors.txt`` with their diffs.

Requires ``pip install -e ".[mutation]"``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import multiprocessing as mp
import os
import random
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / ".mutation"
EQUIVALENT = REPO / "tests" / "mutation" / "equivalent.toml"

# Operators whose mutants are all but certain to be killed by any test that runs the line (integer
# division or modulo of floats, bit operations on floats) cost time and tell nothing; the rest
# (sibling arithmetic, comparisons, numbers, booleans, negation, loops, exceptions) are kept.
SKIP_OPERATORS = re.compile(
    r"_(FloorDiv|Mod|BitOr|BitAnd|BitXor|LShift|RShift|Invert)\b|_(FloorDiv|Mod|BitOr|BitAnd|BitXor|LShift|RShift)_"
)


def _config() -> dict:
    with (REPO / "pyproject.toml").open("rb") as fh:
        return tomllib.load(fh)["tool"]["assc-verify"]["mutation"]


def _short(module: str) -> str:
    """A module's key (its session files, its table in equivalent.toml): its stem, or parent_stem where another
    listed module has the same stem (control/user.py and dynamics/user.py: control_user, dynamics_user)."""
    return short_name(module, _config()["modules"])


def short_name(module: str, modules: list[str] | dict[str, Any]) -> str:
    """:func:`_short` given the listed modules (the hygiene test uses it too)."""
    p = Path(module)
    if sum(Path(m).stem == p.stem for m in modules) > 1:
        return f"{p.parent.name}_{p.stem}"
    return p.stem


def _resolve(names: list[str], modules: dict[str, list[str]]) -> list[str]:
    if not names:
        return list(modules)
    out = []
    for n in names:
        hits = [m for m in modules if m == n or _short(m) == n]
        if not hits:
            raise SystemExit(f"mutation.py: unknown module {n!r}; known: {', '.join(_short(m) for m in modules)}")
        out += hits
    return out


def _copy_repo(dest: Path, rev: str | None) -> None:
    """The tracked files of the repository in ``dest``: the working tree's versions, or those of a commit."""
    if rev is not None:  # e.g. measure the tests of an earlier commit against the same mutants
        archive = subprocess.run(["git", "archive", rev], cwd=REPO, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
        return
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        src = REPO / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def _test_command(tests: list[str]) -> str:
    return f"{sys.executable} -m pytest -x -q -p no:cacheprovider --no-header -o addopts= " + " ".join(tests)


# ---------------------------------------------------------------- workers (one copy of the repository each)

_WORKDIR: Path | None = None


def _init_worker(queue: mp.Queue) -> None:
    global _WORKDIR
    _WORKDIR = Path(queue.get())
    os.chdir(_WORKDIR)
    os.environ["PYTHONPATH"] = str(_WORKDIR)  # the copy's package, not the installed one
    os.environ["MPLBACKEND"] = "Agg"
    os.environ["HYPOTHESIS_PROFILE"] = "ci"
    os.environ["ASSC_VERIFY_CACHE"] = str(OUT / "cache")


def _run_one(args: tuple[str, list, str, float]):
    from cosmic_ray.mutating import mutate_and_test

    job_id, mutations, command, timeout = args
    t0 = time.perf_counter()
    result = mutate_and_test(mutations=mutations, test_command=command, timeout=timeout)
    return job_id, result, time.perf_counter() - t0


# ---------------------------------------------------------------- sessions


def _digest(module: str, tests: list[str]) -> str:
    """What a session's results depend on, one line each: the module's source, and the tests that judge it."""
    src = hashlib.sha256((REPO / module).read_bytes()).hexdigest()
    h = hashlib.sha256()
    for t in sorted({t.split("::")[0] for t in tests}):
        path = REPO / t
        h.update(t.encode() + (path.read_bytes() if path.exists() else b""))
    h.update(" ".join(tests).encode())
    return f"{src}\n{h.hexdigest()}"


def _session(module: str, tests: list[str], fresh: bool, survivors: bool = False):
    """The module's Cosmic Ray session, started again when the module or its tests changed.

    With ``survivors``, a session whose module is unchanged but whose tests changed is kept: only its
    survivors are run again (``run_module`` picks them), on the understanding that tests were added or
    strengthened, so a mutant killed before is still killed.
    """
    from cosmic_ray.commands.init import init
    from cosmic_ray.work_db import WorkDB, use_db

    OUT.mkdir(exist_ok=True)
    db_path = OUT / f"{_short(module)}.sqlite"
    digest_path = OUT / f"{_short(module)}.digest"
    source = _digest(module, tests)
    old = digest_path.read_text(encoding="utf-8") if digest_path.exists() else ""
    same_module = old.split("\n")[0] == source.split("\n")[0]
    if survivors and not fresh:
        if not (same_module and db_path.exists()):
            raise SystemExit(
                f"mutation.py: --survivors needs a session of the unchanged {module}; run it in full first"
            )
        digest_path.write_text(source, encoding="utf-8")
        return db_path
    if fresh or old != source or not db_path.exists():
        db_path.unlink(missing_ok=True)
        cwd = os.getcwd()
        os.chdir(REPO)
        try:
            with use_db(str(db_path), WorkDB.Mode.create) as db:
                init([Path(module)], db, {})
                keep = [w for w in db.work_items if not SKIP_OPERATORS.search(w.mutations[0].operator_name)]
                db.clear()
                db.add_work_items(keep)
        finally:
            os.chdir(cwd)
        digest_path.write_text(source, encoding="utf-8")
    return db_path


def _baseline(workdir: Path, command: str, timeout: float) -> float:
    env = {
        **os.environ,
        "PYTHONPATH": str(workdir),
        "MPLBACKEND": "Agg",
        "HYPOTHESIS_PROFILE": "ci",
        "ASSC_VERIFY_CACHE": str(OUT / "cache"),
    }
    t0 = time.perf_counter()
    res = subprocess.run(command.split(), cwd=workdir, env=env, capture_output=True, text=True, timeout=timeout)
    if res.returncode != 0:
        raise SystemExit(f"mutation.py: the unmutated tests fail:\n{res.stdout[-3000:]}")
    return time.perf_counter() - t0


def run_module(
    module: str,
    tests: list[str],
    *,
    sample: int | None,
    seed: int,
    workers: int,
    fresh: bool,
    rev: str | None,
    survivors: bool = False,
) -> None:
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome

    db_path = _session(module, tests, fresh, survivors)
    copies = [OUT / f"work-{os.getpid()}-{k}" for k in range(workers)]  # per run: two runs may share OUT
    for c in copies:
        shutil.rmtree(c, ignore_errors=True)
        c.mkdir(parents=True)
        _copy_repo(c, rev)
    tests = [t for t in tests if (copies[0] / t.split("::")[0]).exists()]  # a file a commit lacks is left out
    command = _test_command(tests)
    base = _baseline(copies[0], command, 3600)
    timeout = max(60.0, 5 * base)
    with use_db(str(db_path), WorkDB.Mode.open) as db:
        key = lambda w: (w.mutations[0].start_pos, w.mutations[0].operator_name, w.mutations[0].occurrence)  # noqa: E731
        pending = sorted(db.pending_work_items, key=key)  # the same sample for the same source and seed
        total = db.num_work_items
        done = total - len(pending)
        if survivors:  # only the mutants the earlier tests missed, judged again by the current tests
            pending = sorted(
                (item for item, r in db.completed_work_items if r.test_outcome == TestOutcome.SURVIVED), key=key
            )
    random.Random(seed).shuffle(pending)
    todo = pending if sample is None or survivors else pending[: max(0, sample - (total - len(pending)))]
    print(
        f"{module}: {total} mutants, {done} done, running {len(todo)}"
        f"{' survivors again' if survivors else ''} "
        f"(tests {base:.1f} s unmutated, timeout {timeout:.0f} s, {workers} workers)",
        flush=True,
    )
    queue: mp.Queue = mp.Queue()
    for c in copies:
        queue.put(str(c))
    jobs = [(w.job_id, list(w.mutations), command, timeout) for w in todo]
    t0 = time.perf_counter()
    with mp.Pool(workers, initializer=_init_worker, initargs=(queue,)) as pool:
        for i, (job_id, result, dt) in enumerate(pool.imap_unordered(_run_one, jobs), start=1):
            with use_db(str(db_path), WorkDB.Mode.open) as db:
                db.set_result(job_id, result)
            outcome = result.test_outcome.value if result.test_outcome else result.worker_outcome.value
            print(f"  [{i}/{len(jobs)}] {outcome:<11} {dt:5.1f} s", flush=True)
    print(f"  {len(jobs)} mutants in {time.perf_counter() - t0:.0f} s", flush=True)
    for c in copies:
        shutil.rmtree(c, ignore_errors=True)


# ---------------------------------------------------------------- scores


def _changed_lines(diff: str) -> tuple[str, str]:
    minus = [ln[1:].strip() for ln in diff.splitlines() if ln.startswith("-") and not ln.startswith("---")]
    plus = [ln[1:].strip() for ln in diff.splitlines() if ln.startswith("+") and not ln.startswith("+++")]
    return " ".join(minus), " ".join(plus)


def _equivalents() -> dict[str, list[dict]]:
    if not EQUIVALENT.exists():
        return {}
    with EQUIVALENT.open("rb") as fh:
        return tomllib.load(fh)


def occurrence(source_lines: list[str], line: int) -> int:
    """Which line with the same (stripped) text as line ``line`` (1-based) it is: 1 for the first such line."""
    text = source_lines[line - 1].strip()
    return sum(1 for ln in source_lines[:line] if ln.strip() == text)


def matches(entry: dict, before: str, after: str, operator: str, nth: int) -> bool:
    """Whether an equivalent-mutant entry covers a surviving mutant: the same changed text before and after,
    the entry's ``operator`` (Cosmic Ray's name, e.g. ``core/ReplaceComparisonOperator_Eq_LtE``) where it
    names one, and, where the text stands on several lines of the module, one of the entry's
    ``occurrences`` (1-based among those lines; the hygiene test requires them there), so that an entry
    written for one line never covers a different mutant on another."""
    if (entry["before"].strip(), entry["after"].strip()) != (before, after):
        return False
    if "operator" in entry and entry["operator"] != operator:
        return False
    return "occurrences" not in entry or nth in entry["occurrences"]


def score(module: str) -> dict:
    """Counts and the adjusted score (killed / (completed - equivalent)) of one module's session."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome, WorkerOutcome

    db_path = OUT / f"{_short(module)}.sqlite"
    if not db_path.exists():
        return {"module": module, "mutants": None}
    eq = _equivalents().get(_short(module), [])
    source = (REPO / module).read_text(encoding="utf-8").splitlines() if (REPO / module).exists() else []
    killed = survived = equivalent = no_test = 0
    survivors = []
    with use_db(str(db_path), WorkDB.Mode.open) as db:
        total = db.num_work_items
        for item, result in db.completed_work_items:
            if result.worker_outcome == WorkerOutcome.NO_TEST:
                no_test += 1
            elif result.test_outcome == TestOutcome.SURVIVED:
                before, after = (k.strip() for k in _changed_lines(result.diff or ""))  # a last line ends bare
                m = item.mutations[0]
                nth = occurrence(source, m.start_pos[0]) if 0 < m.start_pos[0] <= len(source) else 0
                if any(matches(e, before, after, m.operator_name, nth) for e in eq):
                    equivalent += 1
                else:
                    survived += 1
                    survivors.append(f"# {m.operator_name} line {m.start_pos[0]}\n{result.diff}\n")
            else:  # killed, timed out, or incompetent (the mutant cannot even be imported)
                killed += 1
    done = killed + survived + equivalent
    (OUT / f"{_short(module)}.survivors.txt").write_text("\n".join(survivors), encoding="utf-8")
    return {
        "module": module,
        "mutants": total,
        "completed": done,
        "killed": killed,
        "survived": survived,
        "equivalent": equivalent,
        "no_mutation": no_test,
        "score": killed / (done - equivalent) if done > equivalent else None,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--module", action="append", default=[], help="module (path or stem); default every listed one")
    p.add_argument("--sample", type=int, default=None, help="mutants per module to have run (default all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sample")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--fresh", action="store_true", help="start the modules' sessions again")
    p.add_argument(
        "--survivors",
        action="store_true",
        help="only run the survivors again, against the current tests (the module must be unchanged)",
    )
    p.add_argument("--rev", default=None, help="test with the files of this commit (default: the working tree)")
    p.add_argument("--out", default=None, help="folder of the sessions (default .mutation/)")
    p.add_argument("--report", action="store_true", help="only print the scores so far")
    p.add_argument("--json", action="store_true", help="print the scores as JSON")
    args = p.parse_args()
    global OUT
    if args.out:
        OUT = Path(args.out).resolve()
    cfg = _config()
    modules = _resolve(args.module, cfg["modules"])
    if not args.report:
        for m in modules:
            run_module(
                m,
                cfg["modules"][m],
                sample=args.sample,
                seed=args.seed,
                workers=args.workers,
                fresh=args.fresh,
                rev=args.rev,
                survivors=args.survivors,
            )
    rows = [score(m) for m in modules]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'module':<34}{'mutants':>8}{'run':>6}{'killed':>8}{'survived':>9}{'equiv.':>7}{'score':>8}")
    for r in rows:
        if r["mutants"] is None:
            print(f"{r['module']:<34}{'not run':>8}")
            continue
        s = "-" if r["score"] is None else f"{r['score']:.1%}"
        print(
            f"{r['module']:<34}{r['mutants']:>8}{r['completed']:>6}{r['killed']:>8}{r['survived']:>9}"
            f"{r['equivalent']:>7}{s:>8}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
