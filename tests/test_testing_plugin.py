"""The pytest plugin ``assc_verify.testing``: a user's test file for their own model and controller.

Two computations agree in each test: the user's closed form and the URDF's rigid-body dynamics (Pinocchio), by
the library's cross-check at its tolerance (1e-9 relative); the strategies' draws and the ranges they are drawn
from.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from importlib.metadata import entry_points
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings

from assc_verify.control.laws import ASSCGains
from assc_verify.plugins import resolve
from assc_verify.testing import boxes, gains, joint_states

ROOT = Path(__file__).resolve().parents[1]
TWO_LINK = ROOT / "docs" / "examples" / "two_link"


def _pytest(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        # one process: the suite's own workers already use every core (addopts -n auto)
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "0", *args],
        capture_output=True, text=True, timeout=600, cwd=cwd,
    )  # fmt: skip


def test_the_plugin_is_registered_and_the_users_test_file_passes() -> None:
    """The pytest11 entry point names assc_verify.testing, pytest offers its --assc-robot option, and
    docs/examples/two_link/test_two_link.py (model against URDF, skew-symmetry, Christoffel, physical
    consistency, PD plus gravity's energy searched and certified, a joint-state strategy) passes."""
    assert "assc_verify.testing" in {e.value for e in entry_points(group="pytest11")}
    assert "--assc-robot" in _pytest("--help").stdout
    out = _pytest(str(TWO_LINK / "test_two_link.py"))
    assert out.returncode == 0 and "4 passed" in out.stdout, out.stdout + out.stderr


def test_a_wrong_model_fails_the_users_test_with_the_term_and_the_numbers(tmp_path: Path) -> None:
    """The two-link closed form with the first joint's gravity term's sign flipped fails assert_matches_urdf,
    and the failure names G, its relative error and the state."""
    for name in ("two_link_planar.py", "parameters.py"):
        shutil.copy(TWO_LINK / name, tmp_path / name)
    model = tmp_path / "two_link_planar.py"
    text = model.read_text(encoding="utf-8")
    wrong = text.replace("(m1 * lc1 + m2 * l1) * g * np.cos(q[0])", "-(m1 * lc1 + m2 * l1) * g * np.cos(q[0])")
    assert wrong != text
    model.write_text(wrong, encoding="utf-8")
    (tmp_path / "test_mine.py").write_text(
        "from assc_verify.testing import assert_matches_urdf\n\n\n"
        "def test_mine():\n"
        f"    assert_matches_urdf({str(model)!r} + ':dynamics', {str(ROOT / 'urdf' / 'two_link_planar.urdf')!r})\n",
        encoding="utf-8",
    )
    out = _pytest(str(tmp_path / "test_mine.py"), cwd=tmp_path)
    assert out.returncode == 1
    assert "differ from the URDF" in out.stdout and "G" in out.stdout and "relative error" in out.stdout


@settings(max_examples=200, deadline=None)
@given(g=gains(ASSCGains), box=boxes([-1.0, 0.0], [1.0, 5.0]))
def test_the_strategies_draw_inside_their_ranges(g: ASSCGains, box: tuple) -> None:
    """gains(ASSCGains) keeps each value with a plausible or what-if range inside it (K within its what-if range
    5 to 100 N m s/rad) and the others at the paper's; boxes() gives sub-boxes with lower <= upper."""
    import dataclasses

    for f in dataclasses.fields(ASSCGains):
        rng = f.metadata.get("plausible") or f.metadata.get("what_if")
        v = getattr(g, f.name)
        assert (rng.low <= v <= rng.high) if rng is not None else v == f.default
    lo, hi = box
    assert np.all(lo <= hi) and np.all(lo >= [-1.0, 0.0]) and np.all(hi <= [1.0, 5.0])


def test_a_decrease_that_cannot_be_certified_fails_with_the_bracket() -> None:
    """assert_decreases(certify=True) over a region holding dq = 0 (where the energy's dV/dt = -Kd |dq|^2 is 0, so
    no interval bound is below 0) fails, naming the verdict and the bracket of sup dV/dt; the same call with the
    search alone passes."""
    import pytest

    from assc_verify.plugins import resolve
    from assc_verify.stability.candidate import Region
    from assc_verify.testing import assert_decreases

    arm = resolve(str(ROOT / "urdf" / "two_link_planar.urdf"))
    laws = ROOT / "docs" / "examples" / "controllers"
    law, energy = f"{laws / 'pd_gravity.py'}:pd_gravity", f"{laws / 'lyapunov.py'}:energy"
    region = Region((0.5, 0.3), (0.5, 0.3), rate=2.0, t_max=0.0)
    assert_decreases(law, energy, arm, region, setpoint=[0.5, 0.3], examples=50)
    with pytest.raises(AssertionError) as info:
        assert_decreases(law, energy, arm, region, setpoint=[0.5, 0.3], examples=50, certify=True, boxes=300)
    assert "not certified (undecided)" in str(info.value) and "sup dV/dt in [" in str(info.value)


_LIMITS = SimpleNamespace(lower=[-1.0, 0.0], upper=[1.0, 2.0], velocity_limit=[3.0, 0.0])
_ARM = resolve(str(ROOT / "urdf" / "two_link_planar.urdf"))


@settings(max_examples=100, deadline=None)
@given(state=joint_states(_LIMITS), arm_state=joint_states(_ARM))
def test_joint_states_keep_inside_the_joint_and_rate_limits(state: tuple, arm_state: tuple) -> None:
    """joint_states draws q inside [lower, upper] and each |dq_i| inside its joint's velocity limit, 2 rad/s where
    the URDF gives 0; on the two-link arm inside its URDF's limits (pi rad, 3 rad/s)."""
    q, dq = state
    assert np.all(q >= [-1.0, 0.0]) and np.all(q <= [1.0, 2.0])
    assert abs(dq[0]) <= 3.0 and abs(dq[1]) <= 2.0
    q, dq = arm_state
    assert np.all(q >= _ARM.lower) and np.all(q <= _ARM.upper) and np.all(np.abs(dq) <= _ARM.velocity_limit)
    assert np.all(_ARM.velocity_limit == 3.0)


def test_joint_states_reach_each_joints_own_rate_limit() -> None:
    """The draws use the whole rate range: a rate above 2.5 rad/s on the joint whose limit is 3 rad/s is found
    (a strategy that took 2 rad/s for every joint would not draw one), and none above 2 on the joint with none."""
    from hypothesis import find
    from hypothesis.errors import NoSuchExample

    fast = find(joint_states(_LIMITS), lambda s: abs(s[1][0]) > 2.5)
    assert 2.5 < abs(fast[1][0]) <= 3.0
    try:
        find(joint_states(_LIMITS), lambda s: abs(s[1][1]) > 2.0, settings=settings(max_examples=300))
        raise AssertionError("a rate above 2 rad/s on a joint without a velocity limit")
    except NoSuchExample:
        pass


def _plugin_bad_calls() -> dict:
    from assc_verify import testing
    from assc_verify.robots.scorbot.robot import scorbot

    urdf = str(Path(__file__).resolve().parents[1] / "urdf" / "two_link_planar.urdf")
    model = f"{Path(__file__).resolve().parents[1] / 'docs' / 'examples' / 'two_link' / 'two_link_planar.py'}:dynamics"
    energy = f"{Path(__file__).resolve().parents[1] / 'docs' / 'examples' / 'controllers' / 'lyapunov.py'}:energy"
    robot = scorbot()
    return {
        "assert_matches_urdf(urdf=42)": (lambda: testing.assert_matches_urdf(model, 42), "urdf"),
        "assert_matches_urdf(model=42)": (lambda: testing.assert_matches_urdf(42, urdf), "model"),
        "assert_matches_urdf(samples=0)": (lambda: testing.assert_matches_urdf(model, urdf, samples=0), "samples"),
        "assert_physically_consistent(42)": (lambda: testing.assert_physically_consistent(42), "urdf"),
        "assert_decreases(controller=3.5)": (lambda: testing.assert_decreases(3.5, energy, robot), "controller"),
        "assert_decreases(robot='scorbot')": (lambda: testing.assert_decreases("pdg", energy, "scorbot"), "robot"),
        "assert_decreases(V=42)": (lambda: testing.assert_decreases("pdg", 42, robot), "V"),
        "assert_decreases(region=())": (lambda: testing.assert_decreases("pdg", energy, robot, ()), "region"),
        "assert_decreases(examples=0)": (
            lambda: testing.assert_decreases("pdg", energy, robot, examples=0),
            "examples",
        ),
        "joint_states('scorbot')": (lambda: joint_states("scorbot"), "robot"),
        "joint_states(rate=-1)": (lambda: joint_states(robot, rate=-1.0), "rate"),
        "joint_states(rate=nan)": (lambda: joint_states(robot, rate=float("nan")), "rate"),
        "boxes of unequal sizes": (lambda: boxes([0.0, 0.0], [1.0]), "upper"),
        "boxes lower > upper": (lambda: boxes([1.0], [0.0]), "upper"),
        "boxes NaN": (lambda: boxes([float("nan")], [1.0]), "lower"),
        "boxes to inf": (lambda: boxes([0.0], [float("inf")]), "upper"),
        "gains(int)": (lambda: gains(int), "bundle"),
    }


def test_the_plugins_bad_arguments_are_refused_by_type_or_value_naming_the_argument() -> None:
    """Each bad argument of the plugin's assertions and strategies raises the library's typed error (a TypeError
    or ValueError subclass) naming the argument, not a plain TypeError, AttributeError or hypothesis's
    InvalidArgument from deep inside."""
    from assc_verify.errors import ArgumentTypeError, AsscError, OptionError

    for what, (call, name) in _plugin_bad_calls().items():
        try:
            call()
        except AsscError as exc:
            got = (
                exc.name if isinstance(exc, ArgumentTypeError) else exc.option if isinstance(exc, OptionError) else None
            )
            assert got == name, (what, exc)
        else:
            raise AssertionError(f"{what} was accepted")
