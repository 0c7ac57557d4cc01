"""Property-based test of the command line: whatever the arguments, no traceback and an honest exit code.

hypothesis builds argument lists for every command from numbers at and past the edges of each
option (zero, negative, tiny, huge, infinite, NaN, text, empty) and from mutated copies of the
library's URDF (an attribute deleted, a number replaced by NaN or a huge value or text, joint limits
swapped, a tag removed, the file cut short).  For every run:

* no exception leaves ``main`` and nothing on stderr looks like a traceback;
* the exit code is 0 (ran), 1 (a finding), 2 (bad input) or 130 (interrupted);
* exit 2 prints exactly one line on stderr;
* with ``--json`` and exit 0 or 1, stdout is one valid JSON object.

Valid values are kept cheap (short runs, few samples) so that the ``ci`` profile stays within about
a minute (300 examples, about 20 s on 2 cores); ``HYPOTHESIS_PROFILE=thorough`` runs 3000.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from assc_verify.cli import main
from assc_verify.robots.scorbot.urdf import default_urdf_path

EXAMPLES = 3000 if os.environ.get("HYPOTHESIS_PROFILE") == "thorough" else 300

EDGE_FLOATS = ["0", "-0", "-1", "1e-9", "1e-300", "1e9", "1e308", "inf", "-inf", "nan", "abc", "", "1,5"]
EDGE_INTS = ["0", "-1", "2.5", "99999999999", "1e3", "abc", "", "nan"]


def _floats(*valid: str) -> st.SearchStrategy[str]:
    return st.sampled_from([*valid, *EDGE_FLOATS])


def _ints(*valid: str) -> st.SearchStrategy[str]:
    return st.sampled_from([*valid, *EDGE_INTS])


FLAG = st.just(None)
OPTIONS: dict[str, dict[str, st.SearchStrategy[str | None]]] = {
    "crosscheck": {"--samples": _ints("1", "5", "40"), "--seed": _ints("0", "7"), "--json": FLAG},
    "trajectory": {
        "--rate": _floats("3", "50", "1e-9", "1e7"),
        "--duration": _floats("0.5", "2", "0.01"),
        "--elbow": st.sampled_from(["up", "down", "sideways", ""]),
        "--json": FLAG,
    },
    "simulate": {
        "--controller": st.sampled_from(["assc", "asc", "ctc", "pdg", "smc", "ASSC", "", "mpc"]),
        "--robot": st.sampled_from(["nope", "", "/dev/zero", "x" * 3000]),  # only names it must refuse
        "--duration": _floats("0.05", "0.1", "0.3", "0.0003", "0.015"),
        "--step": _floats("2e-4", "5e-3", "1e-9", "3e-4", "0.01"),
        "--log-interval": _floats("0.01", "0.05", "0.0003", "100"),
        "--disturbance": st.sampled_from(["uniform", "sine", "none", "gauss"]),
        "--seed": _ints("0", "3"),
        "--load-change": st.sampled_from(["none", "0.05:2", "100:2", "0:0", "1:inf", "x", "30:2:1", ":"]),
        "--torque-limit": _floats("5", "0.1"),
        "--json": FLAG,
    },
    # stability and validate-params: only values they must refuse (their valid runs, a nested
    # hypothesis search and IPOPT fits of several seconds, are tested in test_stability.py and
    # test_identify_audit.py); at least one of these is always given
    "stability": {
        "--e-max": st.sampled_from(["0", "-1", "7", "1e6", "inf", "nan", "abc", ""]),
        "--de-max": st.sampled_from(["0", "-0.5", "50", "1e308", "nan", "x"]),
        "--examples": st.sampled_from(["0", "-1", "2.5", "99999999999", "abc", ""]),
        "--outside-rate": st.sampled_from(["-1", "nan", "inf", "abc", ""]),
        "--boxes": st.sampled_from(["0", "-5", "2.5", "abc"]),
    },
    "validate-params": {"--samples": st.sampled_from(["0", "3", "-1", "2.5", "100001", "99999999999", "abc", ""])},
    "audit": {
        "--robot": st.sampled_from(["anymal", "nope", "", "ur5_robot", "bolt", "double_pendulum"]),
        "--json": FLAG,
    },
    "make-urdf": {"--check": FLAG},
    # the commands added since the first sweep: only values they must refuse (a valid sweep, experiment,
    # code generation or report takes seconds to minutes); at least one of these is always given
    "robustness": {
        "--samples": st.sampled_from(["0", "1", "-1", "2.5", "abc", "", "99999999999"]),
        "--range": st.sampled_from(
            ["g=-1:1", "model.g=-10:10", "asc.beta0=0:1:log", "x", "asc.beta0=a:b", "model.g=-1e308:1e308", "="]
        ),
        "--scheduler": st.sampled_from(["bogus://127.0.0.1:1", "", "localhost", "tcp://"]),
        "--claims": st.sampled_from(["no.such", "", ",", "x" * 5000]),
        "--out": st.sampled_from(["", " "]),
        "--method": st.sampled_from(["grid", ""]),
    },
    "experiment": {
        "--controller": st.sampled_from(["mpc", "", "ASSC"]),
        "--period": st.sampled_from(["0", "-0.01", "nan", "inf", "abc", "1e-12"]),
        "--counts": st.sampled_from(["0", "-1", "nan", "abc"]),  # a float: the sweep varies it continuously
        "--without": st.sampled_from(["bogus", "rotor", "back_emf,,nothing"]),
        "--warm-start": st.sampled_from(["hot", ""]),
        "--supply": st.sampled_from(["0", "-5", "nan", "inf"]),
    },
    "codegen": {
        "--controller": st.sampled_from(["mpc", "", "ASSC"]),
        "--precision": st.sampled_from(["half", ""]),
        "--out": st.sampled_from(["", "/dev/null/x"]),
    },
    "report": {
        "--out": st.sampled_from(["", " ", "/dev/null"]),
        "--robustness": st.sampled_from(["", "/nonexistent/sweep", "/dev"]),
        "--urdf": st.sampled_from(["", "/dev/zero", "/nonexistent.urdf"]),
        "--samples": st.sampled_from(["0", "-1", "abc"]),
        "--workers": st.sampled_from(["0", "-1", "x"]),
        "--robot": st.sampled_from(["nope", "", "/dev/zero"]),
    },
}
REFUSAL_ONLY = ("stability", "validate-params", "robustness", "experiment", "codegen", "report")
"""Commands whose fuzzed values are all invalid: every run is refused in one line, before any work."""

# commands weighted by how much there is to try in each
COMMANDS = [*OPTIONS, "simulate", "simulate", "trajectory", "crosscheck-urdf", "crosscheck-urdf", "audit-urdf"]
URDF_TEXT = default_urdf_path().read_text(encoding="utf-8")
_ATTR = re.compile(r'\s(\w+)="([^"]*)"')
_NUMBER = re.compile(r'(?<=")-?[0-9][0-9.e+-]*(?=[" ])')
_TAGS = ["inertia", "mass", "axis", "limit", "origin", "inertial", "parent", "child", "dynamics"]


@st.composite
def mutated_urdf(draw: st.DrawFn) -> str:
    text = URDF_TEXT
    kind = draw(st.sampled_from(["delete attribute", "replace number", "swap limits", "remove tag", "truncate"]))
    if kind == "delete attribute":
        spans = [m.span() for m in _ATTR.finditer(text)]
        a, b = spans[draw(st.integers(0, len(spans) - 1))]
        return text[:a] + text[b:]
    if kind == "replace number":
        spans = [m.span() for m in _NUMBER.finditer(text)]
        a, b = spans[draw(st.integers(0, len(spans) - 1))]
        value = draw(st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e308", "-1e308", "abc", ""]))
        return text[:a] + value + text[b:]
    if kind == "swap limits":
        return re.sub(r'lower="([^"]*)" upper="([^"]*)"', r'lower="\2" upper="\1"', text)
    if kind == "remove tag":
        tag = draw(st.sampled_from(_TAGS))
        spans = [m.span() for m in re.finditer(rf"<{tag}\b[^>]*/>|<{tag}\b.*?</{tag}>", text, re.S)]
        a, b = spans[draw(st.integers(0, len(spans) - 1))]
        return text[:a] + text[b:]
    return text[: draw(st.integers(0, len(text) - 1))]


@st.composite
def argument_lists(draw: st.DrawFn, urdf_dir: Path) -> list[str]:
    command = draw(st.sampled_from(COMMANDS))
    argv: list[str] = []
    if command in ("crosscheck-urdf", "audit-urdf"):
        path = urdf_dir / f"m{draw(st.integers(0, 10**9))}.urdf"
        path.write_text(draw(mutated_urdf()), encoding="utf-8")
        command = command.split("-")[0]
        argv += ["--urdf", str(path)]
        if command == "crosscheck":
            argv += ["--samples", "20"]
    options = OPTIONS[command]
    chosen = draw(st.lists(st.sampled_from(sorted(options)), unique=True, max_size=len(options)))
    if command == "simulate" and "--controller" not in chosen:
        chosen.append("--controller")
    if command in REFUSAL_ONLY and not chosen:
        chosen.append(draw(st.sampled_from(sorted(options))))
    if command == "audit" and "--urdf" not in argv and "--robot" not in chosen:
        chosen.append("--robot")
    for opt in chosen:
        value = draw(options[opt])
        argv += [opt] if value is None else [opt, value]
    return [command, *argv]


@pytest.fixture(scope="module")
def urdf_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def _run(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(data=st.data())
def test_the_command_line_never_tracebacks(urdf_dir: Path, data: st.DataObject) -> None:
    argv = data.draw(argument_lists(urdf_dir), label="argv")
    code, out, err = _run(argv)
    event(f"{argv[0]} exit {code}")  # pytest --hypothesis-show-statistics shows the mix
    assert "Traceback" not in err, err
    assert code in (0, 1, 2, 130), (code, err)
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err
        assert len(err) < 1000, "a value quoted whole"
    if argv[0] in REFUSAL_ONLY:
        assert code == 2, (argv, code, err)
    if "--json" in argv and code in (0, 1):
        assert isinstance(json.loads(out), dict)


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--controller", "assc", "--duration", "1e308"],
        ["trajectory", "--rate", "1e308"],
        ["crosscheck", "--samples", "99999999999"],
        ["simulate", "--controller", "assc", "--duration", "0.015"],
    ],
)
def test_edge_values_that_once_crashed_are_refused(argv: list[str]) -> None:
    """Fixed examples beside the random ones, so that the known edges are always tried."""
    code, _, err = _run(argv)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
