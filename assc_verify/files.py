"""The files and folders a user names: reading them (regular files only, of a bounded size, as UTF-8 text),
writing them, the output folders that are built beside their place and moved into it when complete, and the
conversion of results to JSON (the report's ``results.json`` and every command's ``--json``).

A path the user gives may be a device (``/dev/zero`` never ends), a FIFO (opening it blocks until a
writer comes), a folder or a file larger than anything the library reads.  Every user-named input goes
through :func:`read_user_text`, which refuses each of these before reading a byte, so that no command
can hang or fill the memory on what it was pointed at.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from assc_verify.errors import OptionError

MAX_INPUT_BYTES = 64 * 2**20
"""Largest file the library reads [bytes]: far above any URDF, model or stored result it writes (the
largest shipped URDFs are a few MB), far below what would strain the machine's memory."""


def read_user_text(path: str | os.PathLike[str], option: str, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """The text of a regular UTF-8 file of at most ``max_bytes`` bytes.

    Args:
        path: the file.
        option: the option or argument that named it, for the message (``"--out"``, ``"urdf"``).
        max_bytes: the size limit [bytes].

    Raises:
        OptionError: no such file, not a regular file (folder, device, FIFO, socket), too large,
            unreadable or not UTF-8; the message says which.
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise OptionError(option, str(path), "no such file") from None
    except OSError as exc:  # a name too long, a loop of links, a folder without permission...
        raise OptionError(option, str(path), f"cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a device, FIFO or socket"
        raise OptionError(option, str(path), f"is not a regular file ({kind})")
    if st.st_size > max_bytes:
        raise OptionError(option, str(path), f"is {st.st_size:,} bytes; at most {max_bytes:,} are read")
    try:
        # O_NONBLOCK: should the path have been swapped for a FIFO since the stat, opening it does not block
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise OptionError(option, str(path), "is not a regular file")
            data = f.read(max_bytes + 1)
    except OSError as exc:
        raise OptionError(option, str(path), f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > max_bytes:
        raise OptionError(option, str(path), f"is larger than {max_bytes:,} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise OptionError(option, str(path), "is not a text file (not UTF-8)") from None


def check_output_path(path: str | os.PathLike[str], option: str) -> None:
    """Refuse, before any work, a place a file cannot be written to as a file: a folder, a FIFO (opening it
    would block until a reader comes) or a socket.  A missing file, a regular one (replaced) and a character
    device (``/dev/null``) are accepted.

    Raises:
        OptionError: under ``option``.
    """
    try:
        st = os.stat(Path(path))
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OptionError(option, str(path), f"cannot be written ({exc.strerror or exc})") from None
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISCHR(st.st_mode)):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO or socket"
        raise OptionError(option, str(path), f"is {kind}, not a file")


def check_new_file(path: str | os.PathLike[str], option: str) -> None:
    """Refuse, before any work, a file that could not be written at the end: :func:`check_output_path`, and its
    folder must exist and take a new file (tried: a probe file made and removed there, which a read-only mount,
    /proc or a folder without write permission refuses).

    Raises:
        OptionError: under ``option``.
    """
    check_output_path(path, option)
    folder = Path(path).parent
    if not folder.is_dir():
        raise OptionError(option, str(path), f"its folder {folder} does not exist")
    try:
        fd, probe = tempfile.mkstemp(prefix=".assc-verify-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OptionError(option, str(path), f"cannot be written in {folder} ({exc.strerror or exc})") from None


def write_user_text(path: str | os.PathLike[str], text: str, option: str) -> None:
    """Write ``text`` to a file the user named (:func:`check_output_path` first), replacing a regular file.

    Raises:
        OptionError: under ``option``: not a place a file can be written, or the write failed.
    """
    check_output_path(path, option)
    try:
        with open(Path(path), "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as exc:
        raise OptionError(option, str(path), f"cannot be written ({exc.strerror or exc})") from None


def prepare_out_dir(out: str | os.PathLike[str], option: str = "out") -> Path:
    """Create the output folder, or raise :class:`OptionError` naming it (under ``option``)."""
    if not isinstance(out, (str, os.PathLike)) or str(out) == "":
        raise OptionError(option, out, "must be a folder path")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise OptionError(option, str(out), "exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write_probe"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OptionError(option, str(out), f"cannot be written ({exc.strerror or exc})") from exc
    return path


@contextlib.contextmanager
def staged_dir(out: str | Path, option: str = "out") -> Iterator[Path]:
    """A fresh folder beside ``out`` to build into; moved into place as ``out`` only if the block completes.

    An exception or an interrupt inside the block removes the staging folder and leaves ``out``
    as it was (an older complete report, or nothing), so a report is never a mix of two runs.
    """
    if not isinstance(out, (str, Path)) or str(out).strip() == "":
        raise OptionError(option, out, "must be a folder path (an empty path is refused)")
    target = Path(out)
    if target.exists() and not target.is_dir():
        raise OptionError(option, str(out), "exists and is not a directory")
    if target.name in ("", ".", "..") or target.resolve() == Path.cwd().resolve():
        raise OptionError(option, str(out), "names the working folder (or its parent), which cannot be replaced")
    parent = prepare_out_dir(target.parent if str(target.parent) else ".", option)
    if target.exists():
        _check_replaceable(target, option)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=parent))
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(stage, 0o777 & ~umask)  # mkdtemp's 0700 would make the report private
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    old = None
    try:
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=parent))
            target.rename(old / target.name)
        stage.rename(target)
    except OSError as exc:  # the checks above make this rare (a folder changed meanwhile): undo, leave nothing
        if old is not None and (old / target.name).exists() and not target.exists():
            (old / target.name).rename(target)
        shutil.rmtree(stage, ignore_errors=True)
        raise OptionError(option, str(out), f"cannot be replaced ({exc.strerror or exc})") from exc
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def _check_replaceable(target: Path, option: str) -> None:
    """Refuse, before any work, an existing folder whose entry cannot be moved (a mount point, a folder in a
    read-only or sticky parent): a complete report could not take its place at the end."""
    probe = target.with_name(f".{target.name}.probe-{os.getpid()}")
    try:
        target.rename(probe)
    except OSError as exc:
        raise OptionError(option, str(target), f"cannot be replaced ({exc.strerror or exc})") from exc
    probe.rename(target)


def relative_to_folder(x: Any, folder: Path) -> Any:
    """``x`` (JSON types) with every string that names a path inside ``folder`` (absolute, or relative to the
    working folder, however written: ``out/../.r.partial-X/embedded/f.c``) replaced by its path relative to
    ``folder``: a report built in a staging folder and moved into place names its files as they are in it."""
    root = folder.resolve()
    marker = root.name

    def fix(v: Any) -> Any:
        if isinstance(v, dict):
            return {k: fix(w) for k, w in v.items()}
        if isinstance(v, list):
            return [fix(w) for w in v]
        if isinstance(v, str) and marker in v:
            try:
                return Path(os.path.normpath(Path(v).resolve())).relative_to(root).as_posix()
            except (ValueError, OSError):
                return v
        return v

    return fix(x)


def to_jsonable(x: Any) -> Any:
    """``x`` with NumPy arrays and numbers, tuples and paths made JSON types; a non-finite float becomes its
    string (``"inf"``, ``"nan"``), which JSON has no number for."""
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else str(v)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, Path):
        return str(x)
    return x
