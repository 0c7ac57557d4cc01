"""The audit's reported fields, recomputed from the file, and its tolerances at both ends of scale.

test_identify_audit.py checks the per-link verdicts. Here every field the audit reports (robot
name, link masses, centres of mass, principal inertias, counts, notes) is compared with what the
URDF itself says, and the tolerance is shown to follow each link's own scale: a relative error of
1e-12 is rounding for a 100 kg link and for a 1 g link alike, and 1e-6 is a real violation at both.
"""

from __future__ import annotations

import dataclasses
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from assc_verify.cli import main
from assc_verify.errors import OptionError
from assc_verify.model.audit import audit_link, audit_urdf, robot_urdf, skew_residual


def _link(name: str, mass: str, com: str, inertia: dict[str, str], rpy: str = "0 0 0") -> str:
    attrs = " ".join(f'{k}="{v}"' for k, v in inertia.items())
    return (
        f'<link name="{name}"><inertial><origin xyz="{com}" rpy="{rpy}"/><mass value="{mass}"/>'
        f"<inertia {attrs}/></inertial></link>"
    )


DIAG = {"ixx": "0.3", "iyy": "0.2", "izz": "0.4", "ixy": "0", "ixz": "0", "iyz": "0"}
BAD = {"ixx": "0.1", "iyy": "0.1", "izz": "0.5", "ixy": "0", "ixz": "0", "iyz": "0"}  # 0.1 + 0.1 < 0.5


def _robot(name: str = "two_links") -> str:
    return (
        f'<robot name="{name}"><link name="base"/>'
        + _link("good", "2.0", "0.1 0.2 0.3", DIAG)
        + _link("bad", "1.0", "0 0 0", BAD, rpy="0 0 1.5707963267948966")
        + '<joint name="j1" type="revolute"><parent link="base"/><child link="good"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j2"/></joint>'
        '<joint name="j2" type="revolute"><parent link="good"/><child link="bad"/><axis xyz="1 0 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        "</robot>"
    )


def test_reported_fields_are_the_files(write_urdf) -> None:
    res = audit_urdf(write_urdf(_robot()))
    assert res.robot == "two_links"
    by = {link.name: link for link in res.links}
    assert list(by) == ["base", "good", "bad"]
    good, bad, base = by["good"], by["bad"], by["base"]
    assert good.mass == 2.0 and good.com == [0.1, 0.2, 0.3]
    assert good.principal_inertias == pytest.approx([0.2, 0.3, 0.4], rel=1e-15)
    assert good.physically_consistent and good.verdict == "consistent" and good.triangle_ok
    # the rotated inertial: principal values are rotation-invariant
    assert bad.principal_inertias == pytest.approx([0.1, 0.1, 0.5], rel=1e-12)
    assert not bad.physically_consistent and "triangle" in bad.verdict and not bad.triangle_ok
    assert base.mass == 0.0 and base.verdict.startswith("frame")
    assert res.n_inconsistent == 1
    d = res.to_dict()
    assert d["n_links"] == 3 and d["n_inconsistent"] == 1 and d["parsers"] == {"yourdfpy": "ok", "pinocchio": "ok"}
    assert any(n.startswith("<mimic> on 1 joint (j1)") for n in res.notes)
    assert res.nv == 2 and res.skew_holds is True and res.skew_max_abs is not None


def test_robot_name_is_the_option_else_the_files(write_urdf) -> None:
    path = write_urdf(_robot("named"), name="stem_of_file.urdf")
    assert audit_urdf(path, robot="given").robot == "given"
    assert audit_urdf(path).robot == "named"
    unnamed = write_urdf(_robot("").replace('<robot name="">', "<robot>"), name="stem_of_file.urdf")
    from assc_verify.errors import UrdfError

    with pytest.raises(UrdfError, match="neither parser"):  # both parsers require the name
        audit_urdf(unnamed)


def test_the_pseudo_inertia_eigenvalue_is_the_smallest_of_J(write_urdf) -> None:
    """min eig of J = [[S, h], [h^T, m]] written out from the file (S = tr(Ic)/2 I - Ic + m c c^T)."""
    good = next(x for x in audit_urdf(write_urdf(_robot())).links if x.name == "good")
    m, c = 2.0, np.array([0.1, 0.2, 0.3])
    Ic = np.diag([0.3, 0.2, 0.4])
    S = 0.5 * np.trace(Ic) * np.eye(3) - Ic + m * np.outer(c, c)
    J = np.block([[S, (m * c)[:, None]], [(m * c)[None, :], np.array([[m]])]])
    assert good.min_pseudo_inertia_eig == pytest.approx(np.linalg.eigvalsh(J)[0], rel=1e-12)


@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e2])
def test_tolerance_follows_the_links_own_scale(scale: float) -> None:
    """A body on the triangle-inequality boundary (a flat plate) is 'boundary' whatever its size, a
    rounding-size violation (1e-12 relative) too; a 1e-6 relative violation is inconsistent."""
    m = scale
    plate = np.diag([1.0, 2.0, 3.0]) * scale  # 1 + 2 = 3: all mass in a plane
    assert "boundary" in audit_link("plate", m, np.zeros(3), plate).verdict
    rounding = plate + np.diag([0.0, 0.0, 3e-12 * scale])
    assert audit_link("plate", m, np.zeros(3), rounding).physically_consistent
    broken = plate + np.diag([0.0, 0.0, 3e-6 * scale])
    res = audit_link("plate", m, np.zeros(3), broken)
    assert not res.physically_consistent and "triangle" in res.verdict


def test_a_link_far_from_its_frame_keeps_its_scale() -> None:
    """The centre of mass 10 m from the link frame makes m r^2 the scale: a 1e-12 relative error passes."""
    I = np.diag([1.0, 1.0, 1.0])
    assert audit_link("far", 1.0, np.array([10.0, 0.0, 0.0]), I).verdict == "consistent"
    assert audit_link("neg", -1e-3, np.zeros(3), I).verdict == "inconsistent: negative mass"


def test_audit_cli_json_matches_the_library(capsys, write_urdf) -> None:
    path = write_urdf(_robot())
    assert main(["audit", "--urdf", str(path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    lib = audit_urdf(path).to_dict()
    assert d["n_inconsistent"] == lib["n_inconsistent"] == 1
    assert [x["name"] for x in d["links"]] == [x["name"] for x in lib["links"]]
    assert d["notes"] == lib["notes"] and d["robot"] == "two_links"


def test_every_link_of_a_shipped_robot_is_audited_with_the_files_mass() -> None:
    path = robot_urdf("ur5_robot")
    res = audit_urdf(path)
    masses = {
        str(link.get("name")): float(link.find("inertial/mass").get("value"))  # type: ignore[union-attr]
        for link in ET.parse(path).getroot().iter("link")
        if link.find("inertial") is not None
    }
    for link in res.links:
        assert link.mass == masses.get(link.name, 0.0)


def test_the_default_seed_is_zero() -> None:
    """Audits are reproducible: the default random states are those of seed 0."""
    path = robot_urdf("ur5_robot")  # six joints: the rounding residual differs from seed to seed
    assert audit_urdf(path).skew_max_abs == audit_urdf(path, seed=0).skew_max_abs
    assert audit_urdf(path, seed=0).skew_max_abs != audit_urdf(path, seed=1).skew_max_abs


def test_inertia_below_the_links_own_scale_is_a_point_mass() -> None:
    """A 1 kg body at its frame's origin has the scale m (r^2 + 1 m^2) = 1 kg m^2: an inertia of 1e-12
    kg m^2 is below its tolerance (1e-9 of the scale), so it is a point mass; 1e-6 kg m^2 is not."""
    tiny = audit_link("tiny", 1.0, np.zeros(3), np.eye(3) * 1e-12)
    assert tiny.verdict == "point mass: consistent but degenerate"
    assert audit_link("small", 1.0, np.zeros(3), np.eye(3) * 1e-6).verdict == "consistent"


def test_a_minute_link_is_judged_at_its_own_scale_not_at_one() -> None:
    """A 1 ug link with 1e-15 kg m^2 moments breaking the triangle inequality by half its size is
    inconsistent: the tolerance follows the link, with no floor at 1 kg m^2."""
    broken = np.diag([1e-15, 1e-15, 3e-15])
    res = audit_link("minute", 1e-9, np.zeros(3), broken)
    assert not res.physically_consistent and "triangle" in res.verdict


def test_an_unknown_robot_name_is_unknown_not_ambiguous() -> None:
    for name in ("a_no_such_robot", "zz_no_such_robot"):
        with pytest.raises(OptionError, match="unknown"):
            robot_urdf(name)


def test_the_skew_check_needs_at_least_one_sample(write_urdf) -> None:
    path = write_urdf(_robot())
    with pytest.raises(OptionError, match="samples"):
        audit_urdf(path, samples=0)
    assert audit_urdf(path, samples=1).skew_holds is True


def test_skew_residual_tolerance_is_rtol_times_the_models_own_scale() -> None:
    """Scale = max(max |dM/dt|, max |M| max |dq|): here max |M| = 1 and max |dq| = 2, so 2, and a
    residual of 1.5e-9 passes at rtol 1e-9 while 2.5e-9 does not."""
    n = 4
    M = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
    dq = np.tile([2.0, -1.0, 0.5], (n, 1))
    zero = np.zeros((n, 3, 3))
    for r, holds in ((1.5e-9, True), (2.5e-9, False)):
        C = zero.copy()
        C[:, 0, 0] = -r / 4  # N = -2C, N + N^T has r at (0, 0)
        residual, ok = skew_residual(zero, C, M, dq)
        assert residual == pytest.approx(r, rel=1e-12) and ok is holds
    tiny = 1e-6 * M  # a robot a million times lighter: its own scale, with no floor at 1
    C = zero.copy()
    C[:, 0, 0] = -1e-12 / 4
    assert skew_residual(zero, C, tiny, dq) == (pytest.approx(1e-12, rel=1e-12), False)
    Mdot = np.broadcast_to(np.diag([5.0, 0.0, 0.0]), (n, 3, 3)).copy()  # max |dM/dt| = 5 > 2
    C = 0.5 * Mdot
    C[:, 1, 1] += -4e-9 / 4
    assert skew_residual(Mdot, C, M, dq)[1] is True  # 4e-9 <= 1e-9 * 5


def test_a_frame_a_thin_rod_and_a_far_link_are_judged_at_their_scale() -> None:
    assert audit_link("frame", 0.0, np.zeros(3), np.zeros((3, 3))).verdict == "frame (no mass, no inertia)"
    rod = audit_link("rod", 1.0, np.zeros(3), np.diag([0.0, 0.5, 0.5]))  # all mass on a line
    assert rod.physically_consistent and rod.triangle_ok and "boundary" in rod.verdict
    far = np.diag([1.0, 1.0, 2.0 + 5e-8])  # 5e-8 past the triangle, against m (r^2 + 1) = 101 kg m^2
    assert audit_link("far", 1.0, np.array([10.0, 0.0, 0.0]), far).physically_consistent
    assert not audit_link("near", 1.0, np.zeros(3), far).physically_consistent  # scale 4: 5e-8 is too much


def test_robot_names_with_and_without_the_suffix_and_an_ambiguous_stem() -> None:
    assert robot_urdf("ur5_robot.urdf") == robot_urdf("ur5_robot") and robot_urdf("ur5_robot").name == "ur5_robot.urdf"
    with pytest.raises(OptionError) as err:
        robot_urdf("anymal")
    msg = str(err.value)
    assert "is ambiguous; candidates: anymal_b_simple_description/anymal, anymal_c_simple_description/anymal" in msg
    assert "ur5_robot" not in msg


def _one_joint(joint: str, name: str = ' name="one"') -> str:
    return f'<robot{name}><link name="base"/>' + _link("arm", "1.0", "0.1 0 0", DIAG) + joint + "</robot>"


def test_a_floating_joint_skips_the_skew_check_a_continuous_one_is_checked_and_a_fixed_robot_has_none(
    write_urdf,
) -> None:
    cont = audit_urdf(write_urdf(_one_joint(
        '<joint name="j" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>'
    )))  # fmt: skip
    # a continuous joint is a revolute joint without limits: one angle, so the skew-symmetry check runs
    assert cont.skew_holds is True and cont.nv == 1 and not any("nq != nv" in n for n in cont.notes)
    free = audit_urdf(write_urdf(_one_joint(
        '<joint name="j" type="floating"><parent link="base"/><child link="arm"/></joint>'
    )))  # fmt: skip
    assert free.skew_max_abs is None and any("nq != nv" in n for n in free.notes) and free.nv == 6
    fixed = audit_urdf(
        write_urdf(_one_joint('<joint name="j" type="fixed"><parent link="base"/><child link="arm"/></joint>'))
    )
    assert fixed.nv == 0 and fixed.skew_max_abs is None and fixed.skew_holds is None
    assert not any("nq != nv" in n for n in fixed.notes)


def test_an_unnamed_robot_gets_a_note_and_a_named_one_none(write_urdf) -> None:
    joint = '<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
    joint += '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    unnamed = audit_urdf(write_urdf(_one_joint(joint, name=' name=""')))  # an empty name: the parsers read it
    named = audit_urdf(write_urdf(_one_joint(joint)))
    note = "<robot> has no name attribute (the URDF specification requires one)"
    assert note in unnamed.notes and note not in named.notes
    assert named.parsers == {"yourdfpy": "ok", "pinocchio": "ok"} and named.skew_holds is True


def test_audit_results_are_immutable_and_take_keywords(write_urdf) -> None:
    res = audit_urdf(path=write_urdf(_robot()), robot="named", samples=3, seed=1)
    assert res.robot == "named"
    for obj in (res, res.links[0]):
        name = dataclasses.fields(obj)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, getattr(obj, name))
    with pytest.raises(OptionError, match="seed"):
        audit_urdf(write_urdf(_robot()), seed=-1)


def test_an_empty_path_is_refused_as_empty() -> None:
    """The audit names an empty path as such, before any file is looked for."""
    from assc_verify.errors import UrdfError
    from assc_verify.model.audit import audit_urdf

    with pytest.raises(UrdfError) as info:
        audit_urdf("")
    assert info.value.reason == "empty path"
