"""The report's jobs' results stored by content, so that a report whose inputs and code have not changed reuses
them (``assc-verify report`` does; ``--fresh`` computes every job again).

A job's result is stored under a key made of what it computes from:

- **its inputs**: the job's name, the report's options that can change a number (all but the worker count, the
  sections skipped, the robustness folder and the store itself), the robot's model digest and, where the robot
  comes from a plug-in outside the library, the source of the modules its callables live in, the content of a
  ``--urdf`` file, and the keys of the jobs whose values it reads;
- **the code**: the library's version and a digest of every file of the package, the versions of the packages
  its numbers come from (NumPy, SciPy, CasADi, Pinocchio, matplotlib, hypothesis, python-flint, MuJoCo, ...),
  Python's, and the compilers and tools the jobs call (each by its path, size and time of change).

The control laws are the exception to "every file": ``control/laws.py`` enters the code digest without its law
classes, and each stored result records the laws its job built (the :class:`~assc_verify.control.laws.
Controller` subclasses constructed while it ran, :func:`assc_verify.control.laws.laws_built`), and those of the
jobs whose values it read, with the digest of each one's source and its gains'.  A result is reused only while
those digests are the laws' current ones: a change to one law computes again the jobs that ran it, and only
those.

Each entry is a folder ``<store>/<key>/``: ``value.pickle`` (the job's value, with every path inside the report's
folder written relative to it), the files the job wrote (the figures its section names, their SVGs, and its own
folder, ``embedded/`` for the generated C) and ``manifest.json`` (the SHA-256 of each, the laws and their
digests, when it was computed).  An entry is read only after every checksum matches; one that does not, or that
cannot be read, is computed again with a line that says so.  Entries are written to a temporary folder and
renamed into place, so that a killed report leaves none half written.  After each report the store keeps its
:data:`KEEP` most recently computed or reused entries (:func:`prune`).  Pickle runs code on loading: the store
is the user's own cache folder, as the compiled code's is, and nothing is read from elsewhere.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import hashlib
import importlib.metadata
import inspect
import json
import os
import pickle
import platform
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

STORE_FORMAT = 1
"""The entries' layout; a change to it is a change to every key."""

PACKAGES = (
    "numpy", "scipy", "casadi", "pin", "matplotlib", "hypothesis", "python-flint", "mujoco", "example-robot-data",
    "yourdfpy", "adam-robotics", "codac",
)  # fmt: skip
"""The installed packages whose versions enter the code digest."""

TOOLS = ("cc", "gcc", "clang", "arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "arm-none-eabi-objdump",
         "qemu-system-arm")  # fmt: skip
"""The programs the jobs may call (the host compiler, the ARM toolchain, QEMU): each enters the code digest by its
path, size and time of change, or as absent."""

NOT_IN_KEY = ("workers", "skip", "robustness", "store", "fresh")
"""Report options that change no job's number."""

_MARK = "\x00report-folder\x00"
_STATS = {"stored_reused": 0, "stored_computed": 0, "stored_refused": 0}


def default_store() -> Path:
    """Where ``assc-verify report`` stores its jobs' results: ``$ASSC_VERIFY_RESULTS``, else ``results/`` in the
    compiled code's cache folder (:func:`assc_verify.compiled.cache_dir`)."""
    env = os.environ.get("ASSC_VERIFY_RESULTS")
    if env:
        return Path(env)
    from assc_verify.compiled import cache_dir

    return cache_dir() / "results"


def store_stats() -> dict[str, float]:
    """This process's counts: results reused, computed (and stored), and refused (checksum or read failure)."""
    return {k: float(v) for k, v in _STATS.items()}


# ----------------------------------------------------------------------------- what a result depends on
def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


_LAWS: list[dict[str, str]] = []


def law_digests() -> dict[str, str]:
    """Each control law class of ``control/laws.py`` (a :class:`Controller` subclass defined there) -> the digest of
    its source and its gains class's; computed once per process (reading a class's source parses its module: about
    20 ms a class), before the report's workers are forked, so that they inherit it."""
    if not _LAWS:
        _LAWS.append(
            {cls.__name__: _sha("\n".join(inspect.getsource(c) for c in _law_classes(cls)).encode()) for cls in _laws()}
        )
    return dict(_LAWS[0])


def _laws() -> list[type]:
    """The law classes defined in ``control/laws.py``: the :class:`Controller` subclasses of that module."""
    from assc_verify.control import laws

    return [
        c for c in vars(laws).values()
        if inspect.isclass(c) and issubclass(c, laws.Controller) and c is not laws.Controller
        and c.__module__ == laws.__name__
    ]  # fmt: skip


def _law_classes(cls: type) -> list[type]:
    """A law's class and, where its ``gains`` field's default is a class defined beside it, that gains class."""
    from assc_verify.control import laws

    f = getattr(cls, "__dataclass_fields__", {}).get("gains")
    gains = getattr(f, "default_factory", None)
    extra = [gains] if inspect.isclass(gains) and gains.__module__ == laws.__name__ else []
    return [cls, *extra]


def _laws_common() -> str:
    """``control/laws.py`` without its law classes (and their gains classes): what every job that builds a law
    shares."""
    from assc_verify.control import laws

    text = inspect.getsource(laws)
    for cls in _laws():
        for c in _law_classes(cls):
            text = text.replace(inspect.getsource(c), f"<law class {c.__name__}>\n")
    return text


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        return f"{name}: absent"
    real = os.path.realpath(path)
    st = os.stat(real)
    return f"{name}: {real} {st.st_size} {st.st_mtime_ns}"


_CODE: list[str] = []


def code_digest() -> str:
    """The digest of the code a job runs (module docstring), computed once per process."""
    if _CODE:
        return _CODE[0]
    import assc_verify

    root = Path(assc_verify.__file__).resolve().parent
    laws = root / "control" / "laws.py"
    h = hashlib.sha256(f"format {STORE_FORMAT}\nassc-verify {assc_verify.__version__}\n".encode())
    for path in sorted(p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        h.update(path.relative_to(root).as_posix().encode() + b"\0")
        h.update(_laws_common().encode() if path == laws else path.read_bytes())
    h.update(f"python {sys.version} {platform.machine()}\n".encode())
    for name in PACKAGES:
        try:
            version = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            version = "absent"
        h.update(f"{name} {version}\n".encode())
    for name in (os.environ.get("CC") or "", *TOOLS):
        if name:
            h.update((_tool(name) + "\n").encode())
    _CODE.append(h.hexdigest())
    return _CODE[0]


def _robot_code(robot: Any) -> str:
    """The source of the modules outside the library that the robot's fields come from (a plug-in's task,
    reference or dynamics model), so that a change to a plug-in's code changes the key."""
    parts = []
    for f in dataclasses.fields(robot) if dataclasses.is_dataclass(robot) else ():
        value = getattr(robot, f.name)
        module = getattr(value, "__module__", None) or type(value).__module__
        if module and not module.startswith(("assc_verify", "builtins", "numpy", "casadi", "pinocchio")):
            mod = sys.modules.get(module)
            file = getattr(mod, "__file__", None)
            if file and Path(file).is_file():
                parts.append(f"{module}:{_sha(Path(file).read_bytes())}")
    return ";".join(sorted(set(parts)))


def job_key(name: str, opts: Any, robot: Any, needs: dict[str, str]) -> str:
    """The key of job ``name`` of a report with options ``opts`` on ``robot`` whose needed jobs have the keys
    ``needs`` (module docstring)."""
    options = {f.name: getattr(opts, f.name) for f in dataclasses.fields(opts) if f.name not in NOT_IN_KEY}
    urdf = options.get("urdf")
    if urdf is not None:
        options["urdf"] = _sha(Path(urdf).read_bytes()) if Path(urdf).is_file() else str(urdf)
    law_digests()  # read once here, in the report's process, and inherited by its forked workers
    inputs = {
        "job": name,
        "options": options,
        "robot": [getattr(robot, "name", None), getattr(robot, "digest", None), _robot_code(robot)],
        "needs": dict(sorted(needs.items())),
        "code": code_digest(),
    }
    return _sha(json.dumps(inputs, sort_keys=True, default=str).encode())[:32]


# ----------------------------------------------------------------------------- paths inside the report's folder
def _relocate(value: Any, fix: Callable[[str], str]) -> Any:
    """``value`` with ``fix`` applied to every string in its dicts, lists, tuples and dataclasses (other objects
    as they are)."""
    if isinstance(value, str):
        return fix(value)
    if isinstance(value, Path):
        return Path(fix(str(value)))
    if isinstance(value, dict):
        return {k: _relocate(v, fix) for k, v in value.items()}
    if isinstance(value, list):
        return [_relocate(v, fix) for v in value]
    if isinstance(value, tuple) and not hasattr(value, "_fields"):
        return tuple(_relocate(v, fix) for v in value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        changes = {f.name: _relocate(getattr(value, f.name), fix) for f in dataclasses.fields(value) if f.init}
        return dataclasses.replace(value, **changes)
    return value


def _inside(folder: Path) -> Callable[[str], str]:
    """A path string inside ``folder`` (as the report's own relative_to_folder finds it) -> the mark and its
    relative path; any other string as it is."""
    from assc_verify.files import relative_to_folder

    root = folder.resolve()

    def fix(s: str) -> str:
        if root.name not in s:
            return s
        rel = relative_to_folder(s, root)
        return s if rel == s else _MARK + rel

    return fix


def _outside(folder: Path) -> Callable[[str], str]:
    return lambda s: str(folder / s[len(_MARK) :]) if s.startswith(_MARK) else s


# ----------------------------------------------------------------------------- the store
def _files(value: Any, out_dir: Path, key: str) -> list[str]:
    """The files a job wrote into ``out_dir``: the figures its value names and their SVGs, and its own folder."""
    names: list[str] = []
    for f in getattr(value, "figures", None) or []:
        for name in (str(f), str(Path(f).with_suffix(".svg"))):
            if (out_dir / name).is_file():
                names.append(name)
    own = out_dir / key
    if own.is_dir():
        names += sorted(p.relative_to(out_dir).as_posix() for p in own.rglob("*") if p.is_file())
    return names


def _say(progress: Callable[[str], None] | None, msg: str) -> None:
    if progress is not None:
        progress(msg)


def load(store: Path, key: str, out_dir: Path, progress: Callable[[str], None] | None = None) -> tuple[bool, Any]:
    """(True, the stored value, its files copied into ``out_dir``) where the entry ``key`` is in ``store``, every
    checksum matches and every law it built is as it was; else (False, None), with a line where an entry was
    there but refused."""
    entry = store / key
    manifest_path = entry / "manifest.json"
    if not manifest_path.is_file():
        return False, None
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        current = law_digests()
        changed = sorted(n for n, d in manifest["laws"].items() if current.get(n) != d)
        if changed:
            _say(progress, f"  the stored result was computed with another {', '.join(changed)}: computed again")
            return False, None
        raw = (entry / "value.pickle").read_bytes()
        if _sha(raw) != manifest["value"]:
            raise ValueError("value.pickle does not match its checksum")
        for name, digest in manifest["files"].items():
            if _sha((entry / "files" / name).read_bytes()) != digest:
                raise ValueError(f"{name} does not match its checksum")
        value = _relocate(pickle.loads(raw), _outside(out_dir))
        for name in manifest["files"]:
            target = out_dir / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(entry / "files" / name, target)
    except (OSError, ValueError, KeyError, TypeError, pickle.UnpicklingError, EOFError, AttributeError) as exc:
        _STATS["stored_refused"] += 1
        _say(progress, f"  the stored result {key} could not be used ({exc}): computed again")
        return False, None
    _STATS["stored_reused"] += 1
    with contextlib.suppress(OSError):  # a used entry is a recent one (prune keeps the most recent)
        os.utime(manifest_path)
    _say(progress, f"  reused the stored result {key} (computed {manifest.get('computed_utc', '?')})")
    return True, value


KEEP = 150
"""Entries a store keeps (about ten reports of the paper's, some 110 MB): :func:`prune` drops the least recently
computed or used beyond it."""


def prune(store: Path, keep: int = KEEP) -> int:
    """Delete the entries of ``store`` beyond the ``keep`` most recently computed or reused (by their manifest's
    time of change), and any half-written temporary folder older than a day; the number deleted."""
    try:
        entries = [e for e in store.iterdir() if e.is_dir()]
    except OSError:
        return 0
    done = 0
    now = time.time()
    for e in entries:
        if e.name.startswith(".") and now - e.stat().st_mtime > 86400:
            shutil.rmtree(e, ignore_errors=True)
            done += 1
    kept = [e for e in entries if not e.name.startswith(".") and (e / "manifest.json").is_file()]
    kept.sort(key=lambda e: (e / "manifest.json").stat().st_mtime, reverse=True)
    for e in kept[keep:]:
        shutil.rmtree(e, ignore_errors=True)
        done += 1
    return done


def save(store: Path, key: str, value: Any, out_dir: Path, job: str, laws: set[str]) -> None:
    """Store ``value`` and the files job ``job`` wrote into ``out_dir`` as the entry ``key`` (module docstring);
    a store that cannot be written is left as it is (the report does not depend on it)."""
    digests = law_digests()
    try:
        raw = pickle.dumps(_relocate(value, _inside(out_dir)), protocol=pickle.HIGHEST_PROTOCOL)
        store.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=store, prefix=f".{key}.") as tmp:
            part = Path(tmp) / "entry"
            (part / "files").mkdir(parents=True)
            (part / "value.pickle").write_bytes(raw)
            files = {}
            for name in _files(value, out_dir, job):
                (part / "files" / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(out_dir / name, part / "files" / name)
                files[name] = _sha((out_dir / name).read_bytes())
            manifest = {
                "job": job,
                "value": _sha(raw),
                "files": files,
                "laws": {n: digests[n] for n in sorted(laws) if n in digests},
                "computed_utc": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            }
            (part / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
            target = store / key
            if target.exists():
                shutil.rmtree(target, ignore_errors=True)
            os.replace(part, target)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        return
    _STATS["stored_computed"] += 1


@dataclasses.dataclass(frozen=True)
class StoredJobs:
    """A report's job runner that reuses stored results: ``runner(job, *args, shared, progress)`` as
    :func:`assc_verify.claims.parallel.run_jobs` calls it, around ``run`` (:func:`assc_verify.claims.plan.run_job`).

    Attributes:
        run: the job runner it wraps.
        store: the folder of the stored results.
        keys: job name -> its key (:func:`job_key`); a job without one is always computed (a part of your own).
        fresh: compute every job and store it again, reusing none.
    """

    run: Callable[..., Any]
    store: Path
    keys: dict[str, str]
    fresh: bool = False

    def __call__(self, job: Any, out_dir: Path, *args: Any) -> Any:
        from assc_verify.control.laws import laws_built

        progress = args[-1]
        key = self.keys.get(job.key)
        if key is None:
            return self.run(job, out_dir, *args)
        if not self.fresh:
            found, value = load(self.store, key, out_dir, progress)
            if found:
                return value
        with laws_built() as laws:
            value = self.run(job, out_dir, *args)
        for need in job.needs:  # the laws behind the values it read are behind its own
            laws |= set(_manifest(self.store, self.keys.get(need)).get("laws", {}))
        save(self.store, key, value, out_dir, job.key, laws)
        return value


def _manifest(store: Path, key: str | None) -> dict[str, Any]:
    """The manifest of the entry ``key`` ({} where there is none or it cannot be read)."""
    if key is None:
        return {}
    try:
        data = json.loads((store / key / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}
