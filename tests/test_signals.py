"""SIGTERM to a command that runs worker processes: exit 143, one line, no process of the run left alive and
no staging folder left behind.

Each test starts the command, waits until its worker processes exist (read from /proc through psutil, which
Dask brings), sends SIGTERM to the command alone (as ``kill PID`` would, not to its process group), and checks
every process that descended from it, the ones started later included, through their pids recorded while it ran.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

CASES = {
    "report": (["report", "--out", "rep", "--quiet"], 2),
    "validate-params": (["validate-params", "--json"], 2),
    "robustness": (["robustness", "--claims", "sim.*", "--samples", "64", "--out", "rob"], 2),
}


def _descendants(pid: int) -> set[int]:
    try:
        return {p.pid for p in psutil.Process(pid).children(recursive=True)}
    except psutil.NoSuchProcess:
        return set()


def _alive(pids: set[int]) -> list[str]:
    alive = []
    for p in pids:
        try:
            proc = psutil.Process(p)
            if proc.status() != psutil.STATUS_ZOMBIE:
                alive.append(f"{p} ({' '.join(proc.cmdline())[:80]})")
        except psutil.NoSuchProcess:
            pass
    return alive


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the process tree from /proc")
@pytest.mark.parametrize("command", list(CASES))
def test_sigterm_leaves_no_process_and_no_staging_folder(command: str, tmp_path: Path) -> None:
    argv, workers = CASES[command]
    proc = subprocess.Popen(
        [sys.executable, "-m", "assc_verify.cli", *argv],
        cwd=tmp_path,
        # the environment as the test has it: its own, empty result store (tests/conftest.py), so that the
        # report computes its jobs rather than reading them stored by an earlier report of the same code
        env={**os.environ, "MPLBACKEND": "Agg"},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        seen |= _descendants(proc.pid)
        if len(seen) >= workers:
            break
        time.sleep(0.05)
    assert proc.poll() is None, f"{command} ended before its workers started"
    assert len(seen) >= workers, f"{command} started {len(seen)} worker processes in 120 s"
    t_end = time.monotonic() + 1.0  # let the run get going (workers busy with their jobs)
    while time.monotonic() < t_end:
        seen |= _descendants(proc.pid)
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err, err
    deadline = time.monotonic() + 5.0
    while _alive(seen) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(seen), f"still running 5 s after the command ended: {_alive(seen)}"
    left = [p.name for p in tmp_path.rglob(".*") if ".partial-" in p.name or ".old-" in p.name]
    assert not left, f"staging folders left: {left}"
    assert not (tmp_path / "rep").exists(), "an interrupted report must not appear"


def test_a_sigterm_that_lands_in_a_finaliser_still_stops_the_command() -> None:
    """SIGTERM while the main thread runs a __del__ (or a garbage-collector callback, as Dask's): Python swallows
    what the handler raises there ("Exception ignored in ..."), so the command must get it again once the
    finaliser has returned.  Without the re-delivery no Terminated reaches this frame."""
    from assc_verify.cli.app import on_sigterm_raise
    from assc_verify.errors import Terminated

    class Finaliser:
        def __del__(self) -> None:
            os.kill(os.getpid(), signal.SIGTERM)  # the handler runs at the next bytecode, still in here
            for _ in range(1000):
                pass

    hook, handler = sys.unraisablehook, signal.getsignal(signal.SIGTERM)
    restore = on_sigterm_raise()
    try:
        with pytest.raises(Terminated):
            Finaliser()  # dropped at once: __del__ runs here
            time.sleep(1.0)  # the command's own work, where the re-delivered SIGTERM lands
    finally:
        restore()
    assert sys.unraisablehook is hook and signal.getsignal(signal.SIGTERM) is handler  # both put back


@pytest.mark.parametrize(
    "outcome", ["raises NotImplementedError", "returns 0", "raises an AsscError", "raises KeyboardInterrupt"]
)
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_that_a_library_swallows_still_stops_with_its_exit(monkeypatch, capsys, outcome, sig, code) -> None:
    """A Ctrl-C (or SIGTERM) that arrives inside CasADi comes back as NotImplementedError ('Wrong number or type
    of arguments'), or is swallowed and the command goes on to its end, or turns into another error: the handlers
    noted it, so the command exits 130 (143) with 'interrupted' ('terminated'), not 70, 0 or 2."""
    from assc_verify import interrupt
    from assc_verify.cli import app, main
    from assc_verify.errors import OptionError

    def command(args):
        interrupt.note(sig)  # what the handler records when the signal arrives
        if outcome == "raises NotImplementedError":
            raise NotImplementedError("Wrong number or type of arguments for overloaded function")
        if outcome == "raises an AsscError":
            raise OptionError("samples", 3, "stand-in")
        if outcome == "raises KeyboardInterrupt":
            raise KeyboardInterrupt
        return 0

    monkeypatch.setitem(app.COMMANDS, "trajectory", type("C", (), {"run": staticmethod(command)}))
    assert main(["trajectory"]) == code
    err = capsys.readouterr().err
    assert err.strip().splitlines()[-1].endswith("interrupted" if code == 130 else "terminated (SIGTERM)"), err
    assert "internal error" not in err and "error:" not in err
