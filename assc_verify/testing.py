"""The library's checks in your own test suite: a pytest plugin (registered as ``assc_verify`` through the
``pytest11`` entry point, so installing the library is enough).

Assertions that fail with the sample and the numbers:

* :func:`assert_matches_urdf`, :func:`assert_skew_symmetric`, :func:`assert_christoffel`: your closed form
  (``FILE.py:NAME``, or a loaded model) against a URDF's rigid-body dynamics, by the library's cross-check
  (:func:`assc_verify.model.crosscheck.crosscheck`) at seeded samples of the joint box;
* :func:`assert_physically_consistent`: every declared link of a URDF could be a rigid body (the audit);
* :func:`assert_decreases`: a Lyapunov candidate along a law's closed loop (:mod:`assc_verify.stability.
  candidate`), searched by hypothesis.

hypothesis strategies: :func:`joint_states` (inside a robot's joint and rate limits), :func:`boxes`
(sub-boxes of a box), :func:`gains` (a gain bundle with every assumed value inside its plausible range).  The
fixture ``robot`` is the paper's Scorbot-ER, or ``--assc-robot NAME_OR_URDF`` on the pytest command line, or
``@pytest.mark.parametrize("robot", [...], indirect=True)``.

A test file for your own model is a few lines (``docs/examples/two_link/test_two_link.py``)::

    from assc_verify.testing import assert_matches_urdf, assert_skew_symmetric

    def test_my_model():
        assert_matches_urdf("my_model.py:dynamics", "my_robot.urdf")
        assert_skew_symmetric("my_model.py:dynamics", "my_robot.urdf")
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import strategies as st

from assc_verify.errors import ArgumentTypeError, OptionError

__all__ = [
    "assert_christoffel",
    "assert_decreases",
    "assert_matches_urdf",
    "assert_physically_consistent",
    "assert_skew_symmetric",
    "boxes",
    "gains",
    "joint_states",
]


def _fmt(x: Any) -> str:
    return "(" + ", ".join(f"{v:.4g}" for v in np.ravel(x)) + ")"


def _urdf_path(urdf: Any) -> None:
    """Refuse, by type, a URDF that is no path."""
    import os

    from assc_verify._check import require_type

    require_type("urdf", urdf, (str, os.PathLike), "a URDF path")


def _crosscheck(model: Any, urdf: Any, samples: int, seed: int) -> Any:
    from assc_verify._check import integer, require_type
    from assc_verify.dynamics.user import load_user_model
    from assc_verify.model.crosscheck import ClosedForm, crosscheck
    from assc_verify.model.pinocchio_model import RigidBodyModel

    if not isinstance(urdf, RigidBodyModel):
        _urdf_path(urdf)
    require_type("model", model, (str, ClosedForm), "FILE.py:NAME or a loaded model (load_user_model)")
    integer("samples", samples, minimum=1)
    integer("seed", seed, minimum=0)
    rb = urdf if isinstance(urdf, RigidBodyModel) else RigidBodyModel.from_urdf(Path(urdf))
    closed = load_user_model(model, rb.nv) if isinstance(model, str) else model
    return crosscheck(rb, closed, samples=samples, seed=seed)


def assert_matches_urdf(model: Any, urdf: Any, *, samples: int = 200, seed: int = 0) -> None:
    """Every term of the closed form (M, C, C dq, G, F, dM/dt, tau) equals the URDF's rigid-body dynamics
    (Pinocchio) at ``samples`` seeded states, within the cross-check's tolerance; otherwise fails naming the
    worst term, its error and the state."""
    cc = _crosscheck(model, urdf, samples, seed)
    if not cc.agree:
        worst = max((cc.terms[k] for k in cc.disagreeing), key=lambda t: t.max_rel_err)
        raise AssertionError(
            f"{', '.join(cc.disagreeing)} differ from the URDF: worst {worst.name}, relative error "
            f"{worst.max_rel_err:.3g} (tolerance {cc.tolerance.rtol:g}) at phi = {_fmt(worst.worst_phi)} rad, "
            f"dphi = {_fmt(worst.worst_dphi)} rad/s"
        )


def assert_skew_symmetric(model: Any, urdf: Any, *, samples: int = 200, seed: int = 0) -> None:
    """dM/dt - 2C of the closed form is skew-symmetric at the samples (Property 2); fails with the numbers."""
    sk = _crosscheck(model, urdf, samples, seed).skew_paper
    if not sk.holds:
        raise AssertionError(
            f"dM/dt - 2C is not skew-symmetric: max |N + N^T| = {sk.max_abs:.3g} against |dM/dt| up to "
            f"{sk.scale:.3g} (largest |x^T N x| {sk.max_quadratic:.3g})"
        )


def assert_christoffel(model: Any, urdf: Any, *, samples: int = 200, seed: int = 0) -> None:
    """The closed form's C is the Christoffel-symbol matrix of its own M; fails with the largest difference."""
    ch = _crosscheck(model, urdf, samples, seed).christoffel_paper
    if not ch.holds:
        raise AssertionError(
            f"C is not the Christoffel matrix of M: largest difference {ch.max_abs_diff:.3g} (scale {ch.scale:.3g})"
        )


def assert_physically_consistent(urdf: Any) -> None:
    """Every declared link of the URDF could be a rigid body; fails naming each link that cannot and why."""
    from assc_verify.model.audit import inconsistent_links

    _urdf_path(urdf)
    bad = inconsistent_links(urdf)
    if bad:
        raise AssertionError("links no rigid body can have: " + "; ".join(f"{a.name}: {a.verdict}" for a in bad))


def assert_decreases(
    controller: Any,
    V: Any,
    robot: Any,
    region: Any = None,
    *,
    setpoint: Any = None,
    examples: int = 200,
    certify: bool = False,
    boxes: int = 8000,
) -> None:
    """No state of the region where the candidate's exact dV/dt along the closed loop is positive (a hypothesis
    search; :func:`assc_verify.stability.candidate.search_decrease`); fails with the state and dV/dt.  With
    ``certify``, also that the interval branch and bound proves dV/dt < 0 on the whole region within ``boxes``
    boxes (:func:`assc_verify.stability.candidate.certify_decrease`); fails with its bracket of sup dV/dt.

    Args:
        controller: a law (built-in name, ``FILE.py:NAME`` or a Controller).
        V: ``FILE.py:V`` or the function.
        robot: a Robot.
        region: a :class:`~assc_verify.stability.candidate.Region` (default the joint limits in
            the model's coordinates, :meth:`~assc_verify.stability.candidate.Region.of_robot`, |dphi_i| <= 2 rad/s).
    """
    from assc_verify._check import integer, require_type
    from assc_verify.control import load_controller, make_controller
    from assc_verify.control.laws import Controller
    from assc_verify.robot import Robot
    from assc_verify.stability.candidate import Region, certify_decrease, load_candidate, search_decrease

    require_type("controller", controller, (str, Controller), "a law's name, FILE.py:NAME or a Controller")
    require_type("robot", robot, Robot, "a Robot (the robot fixture, load_robot or scorbot())")
    if not (isinstance(V, str) or callable(V)):
        raise ArgumentTypeError("V", V, "FILE.py:V or the candidate function")
    if region is not None:
        require_type("region", region, Region, "a Region (or None for the robot's joint limits)")
    examples = integer("examples", examples, minimum=1)
    boxes = integer("boxes", boxes, minimum=1)
    law = controller if isinstance(controller, Controller) else None
    if law is None:
        law = load_controller(controller, robot) if ":" in controller else make_controller(controller)
    fn = load_candidate(V) if isinstance(V, str) else V
    reg = region or Region.of_robot(robot, t_max=0.0 if setpoint is not None else 50.0)
    res = search_decrease(law, fn, robot, reg, setpoint=setpoint, examples=examples)
    ce = res.counterexample
    if ce is not None:
        raise AssertionError(
            f"dV/dt = {ce['dVdt']:.4g} > 0 at t = {ce['t']:.4g} s, phi = {_fmt(ce['phi'])} rad, "
            f"dphi = {_fmt(ce['dphi'])} rad/s (||e|| = {ce['e_norm']:.4g} rad, V = {ce['V']:.4g})"
        )
    if certify:
        cert = certify_decrease(law, fn, robot, reg, setpoint=setpoint, max_boxes=boxes)
        if cert.verdict != "decreases":
            b = cert.bound
            st = cert.state
            where = "" if st is None else f" at phi = {_fmt(st['phi'])} rad, dphi = {_fmt(st['dphi'])} rad/s"
            if cert.box is not None:
                from assc_verify.stability.candidate.certify import box_text

                where += f", and > {cert.box['dVdt_lower']:.4g} on the whole box {box_text(cert.box)} (rad, rad/s)"
            raise AssertionError(
                f"dV/dt < 0 not certified ({cert.verdict}): sup dV/dt in [{b.found:.4g}, {b.bound:.4g}] after "
                f"{b.boxes} boxes{where}"
            )


DEFAULT_RATE = 2.0
"""[rad/s] the rate bound of a joint whose URDF gives no velocity limit (0 or none): the library's assumed
rate limit of the paper's robot."""


def joint_states(robot: Any, rate: float | None = None) -> st.SearchStrategy[tuple[np.ndarray, np.ndarray]]:
    """(q, dq): joint angles inside the robot's limits [rad] (one turn, [-pi, pi], for a joint without limits)
    and rates inside its rate limits [rad/s].

    Args:
        robot: anything with ``lower`` and ``upper`` joint limits (a Robot, a RigidBodyModel), and optionally
            ``velocity_limit``.
        rate: |dq_i| <= rate for every joint; default each joint's velocity limit (:data:`DEFAULT_RATE` where
            the URDF gives none).
    """
    from assc_verify._check import positive_number
    from assc_verify.robot import joint_box

    if isinstance(robot, str) or not (hasattr(robot, "lower") and hasattr(robot, "upper")):
        raise ArgumentTypeError("robot", robot, "a Robot (or anything with lower and upper joint limits)")
    lo, hi = joint_box(robot.lower, robot.upper)  # a joint without limits over one turn
    if rate is None:
        v = np.asarray(getattr(robot, "velocity_limit", np.zeros_like(lo)), dtype=float)
        limits = np.where(np.isfinite(v) & (v > 0), v, DEFAULT_RATE)
    else:
        limits = np.full(lo.size, positive_number("rate", rate, "rad/s"))
    q = st.tuples(*[st.floats(float(a), float(b)) for a, b in zip(lo, hi, strict=True)])
    dq = st.tuples(*[st.floats(-float(r), float(r)) for r in limits])
    return st.tuples(q, dq).map(lambda x: (np.array(x[0]), np.array(x[1])))


def boxes(lower: Any, upper: Any) -> st.SearchStrategy[tuple[np.ndarray, np.ndarray]]:
    """Sub-boxes (lower, upper) of the box [lower, upper], degenerate (point) sides among them.

    Raises:
        OptionError: corners of other sizes, not finite, or lower > upper.
    """
    from assc_verify._check import finite_array

    lo, hi = finite_array("lower", lower), finite_array("upper", upper)
    if lo.ndim != 1 or lo.shape != hi.shape:
        raise OptionError("upper", upper, f"needs one bound per side of lower ({lo.size}), a flat sequence")
    if np.any(lo > hi):
        raise OptionError("upper", upper, "needs lower <= upper on every side")
    sides = [
        st.tuples(st.floats(float(a), float(b)), st.floats(float(a), float(b))).map(sorted)
        for a, b in zip(lo, hi, strict=True)
    ]
    return st.tuples(*sides).map(lambda s: (np.array([v[0] for v in s]), np.array([v[1] for v in s])))


def gains(bundle: type) -> st.SearchStrategy[Any]:
    """Instances of a gain bundle (a library dataclass with plausible ranges, e.g. ``ASSCGains``) with every value
    that has a plausible range (assumed) or a what-if range (stated) drawn inside it, the others at their
    defaults."""
    if not (isinstance(bundle, type) and dataclasses.is_dataclass(bundle)):
        raise ArgumentTypeError("bundle", bundle, "a gain bundle class (a dataclass such as ASSCGains)")
    fields = {}
    for f in dataclasses.fields(bundle):
        rng = f.metadata.get("plausible") or f.metadata.get("what_if")
        if rng is not None:
            fields[f.name] = st.floats(float(rng.low), float(rng.high))
    return st.fixed_dictionaries(fields).map(lambda kw: bundle(**kw))


def pytest_addoption(parser: Any) -> None:
    parser.addoption(
        "--assc-robot",
        default=None,
        help="assc_verify's robot fixture: a robot plug-in's name, an example-robot-data name or a URDF path "
        "(default: scorbot, the paper's Scorbot-ER)",
    )


@pytest.fixture
def robot(request: Any) -> Any:
    """The robot this test's indirect parameter names, else the one ``--assc-robot`` names, else the default robot
    (the paper's Scorbot-ER), resolved as the command line resolves ``--robot`` (:func:`assc_verify.plugins.resolve`:
    a plug-in's name, an example-robot-data name or a URDF path)."""
    from assc_verify.plugins import resolve

    return resolve(getattr(request, "param", None) or request.config.getoption("--assc-robot"))
