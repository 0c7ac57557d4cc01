"""The regressor fit (is a table a rigid body of this structure?) and the inertia audit of any URDF."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from assc_verify.cli import main
from assc_verify.errors import OptionError, UrdfError
from assc_verify.model.audit import audit_link, audit_urdf, robot_urdf
from assc_verify.robots.scorbot.identify import regressor_fit
from assc_verify.robots.scorbot.params import PaperParameters


def test_paper_table_is_a_rigid_body_of_this_structure(scorbot) -> None:
    """Pinocchio's regressor fits eq. (18)'s torques to rounding (1e-12 relative); 15 of 30 parameters identifiable."""
    f = regressor_fit(scorbot, samples=100)
    assert f.residual < 1e-12
    assert f.rank == 15 and f.n_parameters == 30
    assert f.kappa_map_residual < 1e-12
    A = np.array(f.kappa_map)
    beta = np.array(f.base_parameters)
    assert np.allclose(A @ PaperParameters().kappa()[:7], beta, atol=1e-12)  # the map reproduces the fit


def test_fit_objects_to_a_table_no_rigid_body_produces(scorbot) -> None:
    """kappa2 5 % larger in G3 than in M23 and C: the residual is far above rounding."""
    p = PaperParameters()
    bad = regressor_fit(scorbot, p, gravity_params=dataclasses.replace(p, kappa2=1.05 * p.kappa2), samples=100)
    assert bad.residual > 1e-5


@pytest.mark.parametrize(
    ("mass", "inertia", "expected"),
    [
        (1.0, np.diag([1e-3, 2e-3, 2.5e-3]), "consistent"),
        (-1.0, np.diag([1e-3, 2e-3, 2.5e-3]), "negative mass"),
        (1.0, np.diag([1e-3, 1e-3, 3e-3]), "triangle inequality broken"),
        (1.0, np.zeros((3, 3)), "point mass"),
        (0.0, np.zeros((3, 3)), "frame"),
        (1.0, np.diag([1e-3, 2e-3, 3e-3]), "boundary"),  # Ixx + Iyy = Izz: all mass in a plane
    ],
)
def test_link_verdicts(mass: float, inertia: np.ndarray, expected: str) -> None:
    a = audit_link("l", mass, np.array([0.1, 0.0, 0.0]), inertia)
    assert expected in a.verdict
    assert a.physically_consistent == (expected in ("consistent", "point mass", "frame", "boundary"))


def test_pseudo_inertia_objects_where_the_triangle_inequality_cannot() -> None:
    """A negative mass with a valid inertia passes the triangle inequality; the pseudo-inertia catches it."""
    a = audit_link("l", -0.5, np.zeros(3), np.diag([1e-3, 2e-3, 2.5e-3]))
    assert a.triangle_ok and a.min_pseudo_inertia_eig < 0 and not a.physically_consistent


BAD_LINKS = {
    "negative mass": ('<mass value="0.018018018018018018"/>', '<mass value="-0.018018018018018018"/>'),
    "triangle": ('izz="0.005878"', 'izz="0.05"'),
}


@pytest.mark.parametrize("case", list(BAD_LINKS))
def test_audit_flags_bad_links_without_crashing(case: str, urdf_text: str, write_urdf) -> None:
    old, new = BAD_LINKS[case]
    res = audit_urdf(write_urdf(urdf_text.replace(old, new, 1)))
    assert res.n_inconsistent == 1


def test_audit_of_the_library_urdf_and_a_humanoid(urdf_path) -> None:
    res = audit_urdf(urdf_path)
    verdicts = {link.name: link.verdict for link in res.links}
    assert verdicts["base_link"].startswith("frame") and verdicts["upper_arm"].startswith("boundary")
    assert res.skew_holds
    talos = audit_urdf(robot_urdf("talos_full_v2"))
    assert len(talos.links) > 40 and talos.skew_holds and talos.nv and talos.nv > 30


def test_robot_lookup_and_bad_input(tmp_path, write_urdf) -> None:
    with pytest.raises(OptionError, match="available"):
        robot_urdf("no_such_robot")
    with pytest.raises(UrdfError):
        audit_urdf(write_urdf("not xml"))


def test_audit_cli(capsys) -> None:
    assert main(["audit", "--robot", "ur5_robot", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["robot"] == "ur5_robot" and d["n_inconsistent"] == 0
    for key in (
        "name",
        "mass",
        "com",
        "principal_inertias",
        "triangle_ok",
        "min_pseudo_inertia_eig",
        "physically_consistent",
    ):
        assert key in d["links"][0]
    assert main(["audit", "--robot", "nope"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("changes", "outcome"),
    [
        ({}, "boundary only"),  # the paper's table: planar arm links
        ({"kappa6": 0.0115, "kappa7": 0.0065}, "strictly feasible"),
        ({"kappa6": 0.010}, "impossible"),  # kappa6 < kappa3
        ({"kappa5": 0.005}, "impossible"),  # base body would need a negative yaw inertia
    ],
)
def test_consistency_outcomes(changes: dict, outcome: str) -> None:
    from assc_verify.robots.scorbot.realisation import realise
    from assc_verify.robots.scorbot.validate import consistency

    p = dataclasses.replace(PaperParameters(), **changes)
    c = consistency(p)
    assert c.outcome == outcome
    if outcome != "impossible":  # an independent check: the realisation at the reported m3 is physical
        from assc_verify.robots.scorbot.params import RealisationChoices

        m3 = c.best_m3
        links = realise(p, RealisationChoices(lc3=p.kappa2 / m3, lc2=0.05, sigma_yy2=1e-6, sigma_yy3=1e-6))
        eig = [np.linalg.eigvalsh(link.pseudo_inertia)[0] for link in links[1:]]
        assert min(eig) >= -1e-12


def test_rotor_inertia_range_of_the_paper_table() -> None:
    from assc_verify.robots.scorbot.validate import rotor_inertia_range

    r = rotor_inertia_range()
    assert r["base_yaw"]["max_reflected_kg_m2"] == pytest.approx(0.0025, rel=1e-2)
    assert r["shoulder"]["max_reflected_kg_m2"] < 1e-12 and r["elbow"]["max_reflected_kg_m2"] < 1e-12


def test_validate_params_cli(capsys) -> None:
    assert main(["validate-params", "--samples", "50", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in (
        "regressor_residual",
        "rank",
        "base_parameters",
        "physically_consistent",
        "strictly_feasible",
        "envelope_feasible",
        "envelope",
        "closest_kappa",
        "kappa_mismatch",
        "rotor_inertia_range",
    ):
        assert key in d
    assert d["physically_consistent"] is True and d["strictly_feasible"] is False and d["rank"] == 15


def test_envelope_both_ways() -> None:
    """Inside the Scorbot-sized boxes the table cannot be reproduced; in boxes 20 x larger it can."""
    from assc_verify.robots.scorbot.envelope import Envelope, closest_table

    p = PaperParameters()
    inside = closest_table(p, Envelope())
    assert not inside.feasible and max(abs(m) for m in inside.kappa_mismatch) > 0.1
    big = closest_table(p, Envelope().scaled(20.0))
    assert big.feasible and max(abs(m) for m in big.kappa_mismatch) < 1e-6


def test_envelope_admits_a_table_that_fits_in_the_box() -> None:
    """A table generated (by the independent forward map of realisation.py) from links inside the boxes is
    found realisable inside them."""
    from assc_verify.model.inertial import LinkInertial
    from assc_verify.robots.scorbot.envelope import Envelope, closest_table
    from assc_verify.robots.scorbot.realisation import kappas_from_links

    p = PaperParameters()
    body = LinkInertial("b", 1.0, np.zeros(3), np.diag([1e-3, 1e-3, 1e-3]))
    upper = LinkInertial("u", 0.5, np.array([0.1, 0.0, 0.0]), np.diag([1e-4, 2e-3, 2e-3]))
    fore = LinkInertial("f", 0.3, np.array([0.1, 0.0, 0.0]), np.diag([1e-4, 1e-3, 1e-3]))
    k = kappas_from_links(body, upper, fore, p)
    table = dataclasses.replace(p, **{f"kappa{i + 1}": float(k[i]) for i in range(7)})
    assert closest_table(table, Envelope()).feasible


_LINK = (
    '<link name="b"><inertial><mass value="{m}"/>'
    '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial>{visual}</link>'
)
_JOINT = '<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>{limit}</joint>'
_LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


@pytest.mark.parametrize(
    ("visual", "limit", "rejects"),
    [("", "", "pinocchio"), ("<visual></visual>", _LIMIT, "yourdfpy")],
    ids=["revolute without limits", "visual without geometry"],
)
def test_a_file_one_parser_rejects_is_reported(write_urdf, visual: str, limit: str, rejects: str) -> None:
    """(A mass that is not a number is bad input for every parser now: see test_reliability.py.)"""
    link = _LINK.format(m="1", visual=visual)
    text = f'<robot name="r"><link name="a"/>{link}{_JOINT.format(limit=limit)}</robot>'
    res = audit_urdf(write_urdf(text))
    other = "yourdfpy" if rejects == "pinocchio" else "pinocchio"
    assert res.parsers[rejects].startswith("rejected") and res.parsers[other] == "ok"
    assert res.links


def test_a_file_both_parsers_reject_is_bad_input() -> None:
    """example-robot-data's ur3.urdf has no robot name; both parsers reject it, and the error names both reasons."""
    with pytest.raises(UrdfError, match="yourdfpy.*Pinocchio"):
        audit_urdf(robot_urdf("ur3"))


def test_pseudo_inertia_against_pinocchio(rng) -> None:
    """The library's pseudo-inertia (realisation.py) against Pinocchio's PseudoInertia: 1e-15 absolute."""
    import pinocchio as pin

    from assc_verify.model.inertial import LinkInertial

    for _ in range(10):
        A = rng.normal(size=(3, 3)) * 1e-2
        I = A @ A.T + 1e-3 * np.eye(3)
        m, c = float(rng.uniform(0.1, 3.0)), rng.normal(size=3) * 0.2
        ours = LinkInertial("l", m, c, I).pseudo_inertia
        theirs = pin.Inertia(m, c, I).toPseudoInertia().toMatrix()
        assert np.abs(ours - theirs).max() < 1e-15


def test_audit_cli_malformed_file_exit_2(capsys, write_urdf) -> None:
    assert main(["audit", "--urdf", str(write_urdf("<robot name='x'><link></robot>"))]) == 2
    assert "malformed XML" in capsys.readouterr().err


def test_the_vectorised_slack_is_the_scalar_one_to_the_last_bit() -> None:
    """consistency() evaluates the base body's slack on a 2001-point grid at once; the scalar formula
    point by point must give the same bits (same operations, same order), on 100 perturbed tables."""
    import dataclasses

    from assc_verify.robots.scorbot.validate import _slack, _slack_many

    rng = np.random.default_rng(7)
    p0 = PaperParameters()
    keys = ("kappa1", "kappa3", "kappa4", "kappa5", "kappa6", "kappa7")
    for _ in range(100):
        p = dataclasses.replace(p0, **{k: getattr(p0, k) * rng.uniform(0.5, 1.5) for k in keys})
        grid = np.linspace(0.0, 3.0, 301)
        np.testing.assert_array_equal(_slack_many(p, grid), [_slack(p, m) for m in grid])


def test_a_reused_envelope_solver_gives_what_a_fresh_one_gives() -> None:
    """closest_table builds its NLP once per table and reuses it for every envelope size: a scaled
    envelope solved after others must equal the same envelope solved with an empty cache, exactly."""
    from assc_verify.robots.scorbot import envelope as E

    p = PaperParameters()
    E.closest_table(p, E.Envelope())
    after = E.closest_table(p, E.Envelope().scaled(3.0), seed=2)
    E._SOLVERS.clear()
    fresh = E.closest_table(p, E.Envelope().scaled(3.0), seed=2)
    assert after == fresh


def test_realisable_agrees_with_the_best_start_and_stops_at_the_first_realisation(monkeypatch) -> None:
    """realisable() (any start certifies, stopping at the first) against closest_table().feasible (the
    best of all starts), with the same seeded starts: the same answer where the table cannot be
    realised (scale 1, every start solved) and where it can (scale 20, one solve in this process)."""
    from assc_verify.robots.scorbot import envelope as E

    p = PaperParameters()
    solves: list[int] = []
    real_start = E._start

    def counted(*args):  # type: ignore[no-untyped-def]
        solves.append(1)
        return real_start(*args)

    monkeypatch.setattr(E, "_start", counted)
    for scale, expected in ((1.0, False), (20.0, True)):
        assert E.closest_table(p, E.Envelope().scaled(scale)).feasible is expected
        solves.clear()
        assert E.realisable(p, E.Envelope().scaled(scale)) is expected
        assert len(solves) == (6 if not expected else 1)
    assert E.realisable(p, E.Envelope(), starts=0) is False


def test_validate_params_gives_the_same_on_one_worker_and_on_two() -> None:
    """The envelope fits' starts in this process against the same starts shared by two worker processes:
    the whole result, JSON for JSON (IPOPT is deterministic for a given start)."""
    import json

    from assc_verify.files import to_jsonable
    from assc_verify.robots.scorbot.validate import validate_params

    one = json.dumps(to_jsonable(validate_params(samples=8, workers=1)), sort_keys=True)
    two = json.dumps(to_jsonable(validate_params(samples=8, workers=2)), sort_keys=True)
    assert one == two


@pytest.mark.parametrize("workers", [0, 1.5, "2"])
def test_validate_params_refuses_bad_workers(workers) -> None:
    from assc_verify.errors import AsscError
    from assc_verify.robots.scorbot.validate import validate_params

    with pytest.raises(AsscError, match="workers"):
        validate_params(workers=workers)
