"""Where a report's time goes: per job, per section and per step, on the progress output and in results.json.

The report's jobs (its sections, and the sampled-data bisections the stability section reads) may run
side by side in worker processes; each sends ``start``, ``line`` and ``end`` events with the wall clock and
the CPU time of the process that runs it.  A step is the stretch between two progress lines of one job; its
time is the wall time (and CPU time) until that job's next line (or its end).  Every line is prefixed with the
time since the report began (and, when jobs run side by side, with the job that wrote it), and each job ends with
a line that gives its total.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection
from typing import Any

Progress = Callable[[str], None]


class Timings:
    """Records job, section and step wall times while passing progress lines on (with the elapsed time).

    Args:
        say: where the lines go.
        sections: the keys that are sections (other jobs are timed under ``jobs_s`` only).
        tag: prefix each line with its job's key (for jobs that run side by side).
    """

    def __init__(self, say: Progress, sections: Collection[str] = (), *, tag: bool = False) -> None:
        self._say = say
        self._sections = set(sections)
        self._tag = tag
        self.t0 = time.time()
        self.sections: dict[str, float] = {}
        self.jobs: dict[str, float] = {}
        self.steps: list[dict[str, Any]] = []
        self.jobs_cpu: dict[str, float] = {}
        self._open: dict[str, tuple[float, float | None]] = {}
        self._step: dict[str, tuple[str, float, float | None]] = {}

    def _stamp(self, at: float) -> str:
        return f"[{at - self.t0:6.1f} s]"

    def _line(self, key: str, at: float, msg: str) -> None:
        self._say(f"{self._stamp(at)} [{key}] {msg}" if self._tag else f"{self._stamp(at)} {msg}")

    def _close_step(self, key: str, now: float, cpu: float | None) -> None:
        step = self._step.pop(key, None)
        if step is not None:
            msg, start, cpu0 = step
            row: dict[str, Any] = {"section": key, "step": msg.strip(), "seconds": now - start}
            if cpu is not None and cpu0 is not None:
                row["cpu_s"] = cpu - cpu0
            self.steps.append(row)

    def event(self, kind: str, key: str, msg: str, at: float | None = None, cpu: float | None = None) -> None:
        """A job's ``start`` (msg: its label), progress ``line`` or ``end`` at wall-clock time ``at``, the CPU
        time of the process that runs it then being ``cpu`` (None: not known)."""
        now = time.time() if at is None else at
        if kind == "start":
            self._open[key] = (now, cpu)
            self._say(f"{self._stamp(now)} {msg}")
        elif kind == "line":
            self._close_step(key, now, cpu)
            if key in self._open:
                self._step[key] = (msg, now, cpu)
            self._line(key, now, msg)
        elif kind == "end":
            self._close_step(key, now, cpu)
            start, cpu0 = self._open.pop(key, (now, None))
            took = now - start
            self.jobs[key] = took
            if cpu is not None and cpu0 is not None:
                self.jobs_cpu[key] = cpu - cpu0
            if key in self._sections:
                self.sections[key] = took
                self._say(f"{self._stamp(now)}   section '{key}' took {took:.1f} s")
            else:
                self._say(f"{self._stamp(now)}   job '{key}' took {took:.1f} s")
        else:
            raise ValueError(f"unknown timing event {kind!r}")

    def progress(self, msg: str) -> None:
        """A line of the report itself (not of a job)."""
        self._say(f"{self._stamp(time.time())} {msg}")

    def to_dict(self) -> dict[str, Any]:
        """The timings as results.json writes them (``timings``)."""
        return {
            "total_s": time.time() - self.t0,
            "sections_s": dict(self.sections),
            "jobs_s": dict(self.jobs),
            "jobs_cpu_s": dict(self.jobs_cpu),
            "steps": list(self.steps),
        }
