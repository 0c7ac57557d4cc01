"""The embedded claims of Sec. 3.2: the law fits the STM32F407, and single precision changes nothing.

:func:`evidence` generates the C of one control step of ASSC and ASC, checks it on the host and (where the
toolchain is installed) on an emulated Cortex-M4F, reruns the experiment with the C in the loop, and judges that
loop by the experiment claims' own rules (:func:`loop_verdicts`).  Each claim is declared below with its rule.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from assc_verify.claims.core import CONFIRMED, NOT_CHECKABLE, REFUTED, ClaimSpec, Judgement, Part
from assc_verify.claims.experiment import RunStats, bounds_hold, tracks_better
from assc_verify.claims.rules import ClaimRules


@dataclass(frozen=True)
class EmbeddedEvidence:
    """What the embedded claims' rules read.

    Attributes:
        checks: ``<law>_<precision>`` -> the check of its generated C
            (:meth:`assc_verify.embedded.check.CodegenCheck.to_dict`: host errors and, on the target, the
            instruction count, the time range per step [s], code and stack bytes, whether it matches the host).
        loop: the experiment with the C in the loop (``numbers`` per ``<law>_<precision>``), its verdicts by
            the experiment claims' rules per precision (``verdicts``) and whether they agree (``same_verdicts``).
        period: the paper's control period [s].
        stable_period_motors, stable_period_ideal: the largest stable period with the motors and with an ideal
            torque source [s].
        missing_tools: the target's tools this machine lacks (the target check then did not run).
    """

    checks: Mapping[str, Any]
    loop: Mapping[str, Any]
    period: float
    stable_period_motors: float
    stable_period_ideal: float
    missing_tools: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The numbers as JSON (without the list of missing tools, which the report says in its text)."""
        d = dataclasses.asdict(self)
        del d["missing_tools"]
        return d

    @property
    def targets(self) -> dict[str, Any]:
        """The checks that ran on the target: ``<law>_<precision>`` -> its target numbers."""
        return {k: v["target"] for k, v in self.checks.items() if v.get("target")}


def loop_verdicts(loop: Mapping[str, Any]) -> dict[str, Any]:
    """The experiment's verdicts (error bounds, ASSC better than ASC) with the double- and with the single-
    precision C in the loop, by the experiment claims' own rules, and whether they are the same: ``loop``
    (:func:`assc_verify.embedded.check.single_precision_loop`) with ``verdicts`` and ``same_verdicts``."""
    nums = loop["numbers"]
    verdicts = {}
    for prec in ("double", "single"):
        a, b = nums[f"assc_{prec}"], nums[f"asc_{prec}"]
        verdicts[prec] = {
            "exp.error_bounds": bounds_hold(a["max_after"]),
            "exp.assc_tracks_better": tracks_better(
                RunStats(a["rms"], a["max_norm_after"], float("nan")),
                RunStats(b["rms"], b["max_norm_after"], float("nan")),
            ),
        }
    return {**loop, "verdicts": verdicts, "same_verdicts": verdicts["double"] == verdicts["single"]}


def evidence(
    inputs: Any = None, robot: Any = None, *, seed: int = 0, out: str | Path | None = None, progress: Any = None
) -> EmbeddedEvidence:
    """Generate, build and check the C, and rerun the experiment with it in the loop.

    Args:
        inputs: must be None (the C is generated for the paper's gains and rig, which the sweep does not vary).
        robot: the robot whose law is generated (its model's parameters and reference are the C's inputs) and
            whose emulated rig it runs in; None: the paper's robot at its printed table.
        seed: unused (the checks are deterministic); kept for the common signature of a part's evidence.
        out: the folder the C is written and built in (default: a temporary folder).
        progress: called with one line when the work starts.
    """
    import tempfile

    from assc_verify.embedded.check import embedded_evidence
    from assc_verify.embedded.target import missing_tools
    from assc_verify.errors import OptionError

    if inputs is not None:
        raise OptionError("inputs", inputs, "the embedded claims are judged for the paper's gains and rig")
    if out is None:
        with tempfile.TemporaryDirectory(prefix="assc_embedded_") as tmp:
            return evidence(None, robot, out=Path(tmp), progress=progress)
    missing = tuple(missing_tools())
    if progress is not None:
        progress(
            "  generating C for ASSC and ASC (single and double), building it on the host, replaying the emulated "
            "experiment through it, rerunning the experiment with it in the loop"
            + ("; cross-compiling for the Cortex-M4F and running it under QEMU" if not missing else "")
        )
    from assc_verify.claims.assumptions import Inputs

    ev = embedded_evidence(Path(out), robot=Inputs().robot() if robot is None else robot)
    return EmbeddedEvidence(
        checks=ev["checks"],
        loop=loop_verdicts(ev["loop"]),
        period=ev["period"],
        stable_period_motors=ev["stable_period_motors"],
        stable_period_ideal=ev["stable_period_ideal"],
        missing_tools=missing,
    )


def _budget(ev: EmbeddedEvidence, rules: ClaimRules) -> Judgement:
    """One step of the slower law fits the period at the slow end of its time range (margin: period / time)."""
    targets = ev.targets
    if len(targets) < 2:
        return Judgement(NOT_CHECKABLE)
    worst = max(t["time_per_step_s"][1] for t in targets.values())
    return Judgement(CONFIRMED if worst <= ev.period else REFUTED, float(ev.period / worst))


def _single_precision(ev: EmbeddedEvidence, rules: ClaimRules) -> Judgement:
    """The experiment's verdicts are the same with the single-precision C in the loop as with the double."""
    return Judgement(CONFIRMED if bool(ev.loop["same_verdicts"]) else REFUTED)


CLAIMS = (
    ClaimSpec(
        "emb.stm32_budget",
        "We use the STM32F407 microcontroller to implement the controllers",
        "Sec. 3.2",
        (),
        _budget,
        "budget",
    ),
    ClaimSpec(
        "emb.single_precision",
        "We use the STM32F407 microcontroller to implement the controllers",
        "Sec. 3.2 (the STM32F407's FPU is single precision)",
        (),
        _single_precision,
    ),
)

PART = Part(
    "emb",
    "the law as generated C on the host and on an emulated Cortex-M4F (Sec. 3.2)",
    CLAIMS,
    evidence,
    sweepable=False,
    cost="C generated, built and replayed for two laws and two precisions, the experiment rerun, about 13 s",
)
