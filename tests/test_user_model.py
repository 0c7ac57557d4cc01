"""A user's own closed form: loading it, cross-checking it against its URDF, and objecting to wrong ones.

The two computations: the user's NumPy closed form (the textbook two-link
arm, docs/examples/two_link/) and Pinocchio on urdf/two_link_planar.urdf.
Per-term tolerance 1e-9 of the term's scale (both exact evaluations); the
terms built from the user's derivatives (dM/dt, skew, Christoffel, curl) at
1e-6, since those derivatives are finite differences (module docstring of
assc_verify.model.crosscheck).  The mutants (a sign flipped, a length
changed) are copies of the example with one edit each.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from assc_verify.cli import main
from assc_verify.dynamics.user import load_user_model
from assc_verify.errors import UserModelError
from assc_verify.model.crosscheck import crosscheck
from assc_verify.model.pinocchio_model import RigidBodyModel

from conftest import REPO

EXAMPLE = REPO / "docs" / "examples" / "two_link"
URDF = REPO / "urdf" / "two_link_planar.urdf"


@pytest.fixture(scope="module")
def two_link() -> RigidBodyModel:
    return RigidBodyModel.from_urdf(URDF)


def _copy(tmp_path, edit_model=None, edit_params=None):
    """A copy of the example folder with one textual edit, returning its spec."""
    dst = tmp_path / "two_link"
    shutil.copytree(EXAMPLE, dst)
    for name, edit in (("two_link_planar.py", edit_model), ("parameters.py", edit_params)):
        if edit is not None:
            f = dst / name
            old, new = edit
            text = f.read_text()
            assert old in text, old
            f.write_text(text.replace(old, new, 1))
    return f"{dst / 'two_link_planar.py'}:dynamics"


def test_textbook_model_agrees_with_its_urdf(two_link) -> None:
    """Every term, both skew checks, both Christoffel checks, the potential and the regressor fit."""
    model = load_user_model(f"{EXAMPLE / 'two_link_planar.py'}:dynamics", two_link.nv)
    res = crosscheck(two_link, model, samples=400, seed=3)
    assert res.agree, res.disagreeing
    assert max(t.max_rel_err for k, t in res.terms.items() if k != "dMdt") < 1e-14
    assert res.skew_paper.holds and res.skew_urdf.holds
    assert res.christoffel_paper.holds and res.christoffel_urdf.holds
    assert res.gravity.is_gradient and res.gravity.matches_urdf_potential
    assert res.extra["fits_structure"] and res.extra["regressor_residual"] < 1e-12
    # the planar arm's six base parameters (ZZ1R, MX1R, MY1R, ZZ2, MX2, MY2) out of 2 x 10, on 200 states
    assert res.extra["regressor_rank"] == 6 and res.extra["regressor_parameters"] == 20
    assert res.extra["regressor_samples"] == 200
    assert 0 < res.wall_time_s < 60
    with pytest.raises(TypeError):
        crosscheck(two_link, model, 100)  # samples, seed, ... are keyword-only
    assert res.property1.m_min.value > 0 and res.property1.grid == 0
    # both dM/dt routes (central differences at two steps; Pinocchio's exact one and its differences) agree
    assert res.skew_paper.fd_agrees and res.skew_urdf.fd_agrees
    assert res.skew_paper.fd_max_err < 1e-8 and res.skew_urdf.fd_max_err < 1e-8


def test_sampled_property1_constants_are_the_extremes_over_the_samples(two_link) -> None:
    """m_min, m_max, c_C, b_C, b_G against the samples' eigenvalues and norms (computed here); C linear in dphi."""
    from assc_verify.model.crosscheck import draw_samples, sample_box

    model = load_user_model(f"{EXAMPLE / 'two_link_planar.py'}:dynamics", 2)
    res = crosscheck(two_link, model, samples=300, seed=5)
    rng = np.random.default_rng(5)
    lo, hi, v = sample_box(two_link)
    q, dq, _ = draw_samples(rng, lo, hi, v, 300)
    M, C, G, _ = model.batch_terms(q, dq)
    speed = np.linalg.norm(dq, axis=1)
    normC = np.linalg.norm(C, ord=2, axis=(1, 2))
    p1 = res.property1
    assert p1.m_min.value == pytest.approx(np.linalg.eigvalsh(M)[:, 0].min(), rel=1e-12)
    assert p1.m_max.value == pytest.approx(np.linalg.eigvalsh(M)[:, -1].max(), rel=1e-12)
    assert p1.c_C.value == pytest.approx((normC / speed).max(), rel=1e-12)
    assert p1.b_C.value == pytest.approx(normC.max(), rel=1e-12)
    assert p1.b_G.value == pytest.approx(np.linalg.norm(G, axis=1).max(), rel=1e-12)
    assert p1.homogeneity_error < 1e-12


def test_a_flipped_sign_disagrees(two_link, tmp_path) -> None:
    """h = +m2 l1 lc2 sin q2 instead of -: C, Cv and tau disagree, the Christoffel test objects."""
    spec = _copy(tmp_path, edit_model=("h = -m2 * l1 * lc2 * s2", "h = m2 * l1 * lc2 * s2"))
    res = crosscheck(two_link, load_user_model(spec, 2), samples=200)
    assert not res.agree
    assert {"C", "Cv", "tau"} <= set(res.disagreeing) and "M" not in res.disagreeing
    assert not res.christoffel_paper.holds and not res.skew_paper.holds
    # the pytest plugin's assertions (assc_verify.testing) say the same, with the term and the numbers
    from assc_verify.testing import assert_christoffel, assert_matches_urdf, assert_skew_symmetric

    with pytest.raises(AssertionError, match=r"C, Cv.* differ from the URDF: worst .*relative error"):
        assert_matches_urdf(spec, two_link)
    with pytest.raises(AssertionError, match="not the Christoffel matrix"):
        assert_christoffel(spec, two_link)
    with pytest.raises(AssertionError, match="not skew-symmetric"):
        assert_skew_symmetric(spec, two_link)


def test_a_changed_length_disagrees(two_link, tmp_path) -> None:
    """l1 = 0.51 m instead of 0.5 m in the model's numbers: M, G and tau disagree."""
    spec = _copy(tmp_path, edit_params=("l1, l2 = 0.5, 0.4", "l1, l2 = 0.51, 0.4"))
    res = crosscheck(two_link, load_user_model(spec, 2), samples=200)
    assert {"M", "G", "tau"} <= set(res.disagreeing)
    assert res.terms["M"].max_rel_err > 1e-3
    assert not res.gravity.matches_urdf_potential
    # a length is kinematics, not an inertial parameter: no choice of the URDF links' inertias reproduces it
    assert not res.extra["fits_structure"] and res.extra["regressor_residual"] > 1e-4


def test_a_gravity_without_potential_is_caught(two_link, tmp_path) -> None:
    """G2 with cos(q1) instead of cos(q1 + q2): not a gradient (curl), not a rigid body of the structure."""
    spec = _copy(
        tmp_path,
        edit_model=("m2 * lc2 * g * np.cos(q[0] + q[1]),\n        ]", "m2 * lc2 * g * np.cos(q[0]),\n        ]"),
    )
    res = crosscheck(two_link, load_user_model(spec, 2), samples=200)
    assert "G" in res.disagreeing and not res.gravity.is_gradient
    assert not res.extra["fits_structure"]


def test_angle_map_of_absolute_angles(two_link, tmp_path) -> None:
    """The same arm written in absolute angles phi2 = q1 + q2, with ANGLE_MAP: agrees through the map."""
    f = tmp_path / "absolute.py"
    f.write_text(
        "import numpy as np\n"
        f"import sys; sys.path.insert(0, {str(EXAMPLE)!r})\n"
        "from two_link_planar import dynamics as rel\n"
        "ANGLE_MAP = [[1.0, 0.0], [1.0, 1.0]]\n"
        "T = np.array(ANGLE_MAP); Ti = np.linalg.inv(T)\n"
        "def dynamics(phi, dphi):\n"
        "    M, C, G = rel(Ti @ phi, Ti @ dphi)\n"
        "    return Ti.T @ M @ Ti, Ti.T @ C @ Ti, Ti.T @ G\n"
    )
    model = load_user_model(f"{f}:dynamics", 2)
    assert model.angle_map.T[1, 0] == 1.0
    assert crosscheck(two_link, model, samples=200).agree


def test_the_papers_closed_form_as_a_user_model_agrees_with_the_papers_crosscheck(tmp_path) -> None:
    """Eq. (18) written as a user would (through ANGLE_MAP) gives the paper cross-check's per-term errors (1e-9)."""
    from assc_verify.robots.scorbot.eq18_check import Eq18Model
    from assc_verify.robots.scorbot.urdf import load_scorbot

    f = tmp_path / "eq18.py"
    f.write_text(
        "from assc_verify.robots.scorbot import closed_form as cf\n"
        "from assc_verify.robots.scorbot.angles import SCORBOT_ANGLE_MAP\n"
        "ANGLE_MAP = SCORBOT_ANGLE_MAP.T\n"
        "def eq18(phi, dphi):\n"
        "    return cf.mass_matrix(phi), cf.coriolis_matrix(phi, dphi), cf.gravity(phi), cf.friction(dphi)\n"
    )
    sb = load_scorbot()
    user = crosscheck(sb, load_user_model(f"{f}:eq18", 3), samples=100, seed=4)
    paper = crosscheck(sb, Eq18Model(property1_grid=11), samples=100, seed=4)
    assert user.agree and paper.agree
    for k in ("M", "C", "G", "F", "tau"):
        assert user.terms[k].max_abs_err <= 1e-9 * paper.terms[k].scale
        assert user.terms[k].scale == pytest.approx(paper.terms[k].scale, rel=1e-12)


BAD = {
    "syntax": ("def dynamics(q, dq)\n    return 1\n", "importing"),
    "import": ("import no_such_module_anywhere\n", "ModuleNotFoundError"),
    "shape": (
        "import numpy as np\ndef dynamics(q, dq):\n    return np.eye(3), np.eye(2), np.zeros(2)\n",
        "M has shape",
    ),
    "count": ("import numpy as np\ndef dynamics(q, dq):\n    return np.eye(2), np.eye(2)\n", "must return"),
    "nan": (
        "import numpy as np\ndef dynamics(q, dq):\n    return np.eye(2), np.eye(2), np.full(2, np.nan)\n",
        "not finite",
    ),
    "raises": ("def dynamics(q, dq):\n    raise RuntimeError('boom')\n", "boom"),
    "map": (
        "import numpy as np\nANGLE_MAP = np.eye(3)\n"
        "def dynamics(q, dq):\n    return np.eye(2), np.eye(2), np.zeros(2)\n",
        "ANGLE_MAP is 3x3",
    ),
    "name": ("def helper(q):\n    return q\ndef _private(q):\n    return q\n", "(functions there: helper)"),
    "flat": (
        "import numpy as np\ndef dynamics(q, dq):\n    return np.ones(2), np.eye(2), np.zeros(2)\n",
        "M has shape",
    ),
    "singular_map": (
        "import numpy as np\nANGLE_MAP = [[1.0, 1.0], [1.0, 1.0]]\ndef dynamics(q, dq):\n"
        "    return np.eye(2), np.eye(2), np.zeros(2)\n",
        "ANGLE_MAP is not an invertible square matrix",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_user_models_are_bad_input(case, tmp_path, capsys) -> None:
    """Each bad module is a UserModelError naming the problem, and from the CLI exit 2 with one line on stderr."""
    text, words = BAD[case]
    f = tmp_path / f"bad_{case}.py"
    f.write_text(text)
    with pytest.raises(UserModelError, match=words):
        load_user_model(f"{f}:dynamics", 2)
    code = main(["crosscheck", "--urdf", str(URDF), "--model", f"{f}:dynamics", "--samples", "5"])
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and words in err


@pytest.mark.parametrize("spec", ["no_colon.py", "missing.py:f", ":f", "x.py:not-a-name"])
def test_bad_specs(spec) -> None:
    with pytest.raises(UserModelError):
        load_user_model(spec, 2)


def test_a_file_python_cannot_load_is_bad_input(tmp_path) -> None:
    f = tmp_path / "model.txt"
    f.write_text("def f(q, dq):\n    pass\n")
    with pytest.raises(UserModelError, match="not a Python module"):
        load_user_model(f"{f}:f", 2)


def test_loading_leaves_sys_path_as_it_was(tmp_path) -> None:
    """Also when the module inserts a path of its own (as the absolute-angle example does)."""
    import sys

    before = list(sys.path)
    f = tmp_path / "inserting.py"
    f.write_text(
        "import sys\nimport numpy as np\nsys.path.insert(0, '/nonexistent/for/the/test')\n"
        "def dynamics(q, dq):\n    return np.eye(2), np.zeros((2, 2)), np.zeros(2)\n"
    )
    load_user_model(f"{f}:dynamics", 2)
    assert str(tmp_path) not in sys.path
    sys.path.remove("/nonexistent/for/the/test")
    assert sys.path == before
    load_user_model(f"{EXAMPLE / 'two_link_planar.py'}:dynamics", 2)
    assert sys.path == before


def test_user_model_attributes(tmp_path) -> None:
    """No parameter vector; friction detected from a fourth result and zero otherwise."""
    m3 = load_user_model(f"{EXAMPLE / 'two_link_planar.py'}:dynamics", 2)
    assert m3.nominal.size == 0 and m3.parameter_names == () and not m3.has_friction
    np.testing.assert_array_equal(m3.numpy_terms(np.zeros(2), np.ones(2)).F, np.zeros(2))
    f = tmp_path / "with_friction.py"
    f.write_text(
        "import numpy as np\ndef dynamics(q, dq):\n    return np.eye(2), np.zeros((2, 2)), np.zeros(2), 0.1 * dq\n"
    )
    m4 = load_user_model(f"{f}:dynamics", 2)
    assert m4.has_friction
    np.testing.assert_allclose(m4.numpy_terms(np.zeros(2), np.ones(2)).F, [0.1, 0.1])


def test_cli_exit_codes_and_json(tmp_path, capsys) -> None:
    """exit 0 agree with the paper cross-check's JSON keys and more; exit 1 on the flipped sign."""
    good = f"{EXAMPLE / 'two_link_planar.py'}:dynamics"
    assert main(["crosscheck", "--samples", "20", "--json"]) == 0
    paper_keys = set(json.loads(capsys.readouterr().out))
    code = main(["crosscheck", "--urdf", str(URDF), "--model", good, "--samples", "50", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0 and d["agree"] and paper_keys <= set(d) and d["model"] == good
    bad = _copy(tmp_path, edit_model=("h = -m2 * l1 * lc2 * s2", "h = m2 * l1 * lc2 * s2"))
    code = main(["crosscheck", "--urdf", str(URDF), "--model", bad, "--samples", "50"])
    out = capsys.readouterr().out
    assert code == 1 and "DISAGREE C" in out
    assert main(["crosscheck", "--model", good]) == 2
    assert np.isfinite(d["terms"]["M"]["max_rel_err"])


def test_a_name_that_is_not_a_function_is_refused(tmp_path) -> None:
    f = tmp_path / "not_callable.py"
    f.write_text("dynamics = 3\n")
    with pytest.raises(UserModelError, match="defines no function dynamics"):
        load_user_model(f"{f}:dynamics", 2)


def test_helpers_come_from_the_models_own_folder_first(tmp_path, monkeypatch) -> None:
    """A helper of the same name earlier on sys.path loses to the one beside the model, and is not left cached."""
    import sys

    other, mine = tmp_path / "other", tmp_path / "mine"
    other.mkdir()
    mine.mkdir()
    (other / "arm_numbers.py").write_text("SCALE = 1.0\n")
    (mine / "arm_numbers.py").write_text("SCALE = 2.0\n")
    (mine / "model.py").write_text(
        "import numpy as np\nfrom arm_numbers import SCALE\n"
        "def dynamics(q, dq):\n    return SCALE * np.eye(2), np.zeros((2, 2)), np.zeros(2)\n"
    )
    monkeypatch.syspath_prepend(str(other))
    m = load_user_model(f"{mine / 'model.py'}:dynamics", 2)
    np.testing.assert_array_equal(m.numpy_terms(np.zeros(2), np.zeros(2)).M, 2.0 * np.eye(2))
    assert "arm_numbers" not in sys.modules


def _module(tmp_path, text: str, name: str = "m.py"):
    path = tmp_path / name
    path.write_text(text)
    return path


ONE_JOINT = "import numpy as np\ndef f(q, dq):\n    return np.eye(1), np.zeros((1, 1)), np.zeros(1)\n"


def test_the_joint_count_is_checked_only_where_it_is_given(tmp_path) -> None:
    """n given: at least 1 (a one-joint model loads with n=1, n=0 is refused); n omitted: taken from the module's
    ANGLE_MAP (the two-link example's is 2x2)."""
    from assc_verify.errors import OptionError

    one = _module(tmp_path, ONE_JOINT)
    assert load_user_model(f"{one}:f", 1).n == 1
    with pytest.raises(OptionError) as zero:
        load_user_model(f"{one}:f", 0)
    assert zero.value.option == "n"
    mapped = _module(tmp_path, "ANGLE_MAP = [[1.0]]\n" + ONE_JOINT, "mapped.py")
    assert load_user_model(f"{mapped}:f").n == 1


def test_what_a_user_file_was_to_be_is_named_in_the_refusal(tmp_path) -> None:
    """The same missing file is refused as a model, a part or a Lyapunov candidate, each named so; a module with
    functions but not the one named lists its functions; a spec without a file or with a name that is no
    identifier is said to be no MODULE.py:NAME."""
    from assc_verify.claims.registry import load_part
    from assc_verify.stability.candidate import load_candidate

    missing = str(tmp_path / "missing.py")
    for load, role in ((load_user_model, "model"), (load_part, "part"), (load_candidate, "lyapunov candidate")):
        with pytest.raises(UserModelError) as info:
            load(f"{missing}:x")
        assert str(info.value).startswith(f"{role} "), (role, str(info.value))
    one = _module(tmp_path, ONE_JOINT)
    with pytest.raises(UserModelError) as info:
        load_user_model(f"{one}:g", 1)
    assert "(functions there: f)" in str(info.value)
    with pytest.raises(UserModelError) as info:
        load_part(f"{one}:PART")
    assert "defines no Part PART (Parts there: none)" in str(info.value)
    for spec in (":f", f"{one}:1f"):
        with pytest.raises(UserModelError) as info:
            load_user_model(spec, 1)
        assert "expected MODULE.py:NAME" in str(info.value), spec


def test_a_models_text_or_an_unreadable_angle_map_is_refused_naming_it(tmp_path) -> None:
    """M given as text is 'not numeric'; an ANGLE_MAP whose __array__ raises is the user's failure, said so."""
    text = _module(tmp_path, "import numpy as np\ndef f(q, dq):\n    return 'M', np.zeros((1, 1)), np.zeros(1)\n")
    with pytest.raises(UserModelError) as info:
        load_user_model(f"{text}:f", 1)
    assert "M is not numeric" in str(info.value)
    broken = _module(
        tmp_path,
        "class T:\n    def __array__(self, *a, **k):\n        raise RuntimeError('no map')\nANGLE_MAP = T()\n"
        + ONE_JOINT,
        "broken.py",
    )
    with pytest.raises(UserModelError) as info:
        load_user_model(f"{broken}:f", 1)
    assert "reading its ANGLE_MAP" in str(info.value) and "no map" in str(info.value)


def test_a_helper_package_beside_a_model_is_dropped_after_the_import(tmp_path) -> None:
    """A model that imports helpers.sub from its own folder: after the import neither helpers nor helpers.sub
    stays in sys.modules (another model's folder may have a helpers package of its own)."""
    import sys

    (tmp_path / "helpers").mkdir()
    (tmp_path / "helpers" / "__init__.py").write_text("")
    (tmp_path / "helpers" / "sub.py").write_text("import numpy as np\nEYE = np.eye(1)\n")
    model = _module(
        tmp_path,
        "import numpy as np\nfrom helpers.sub import EYE\ndef f(q, dq):\n    return EYE, 0 * EYE, np.zeros(1)\n",
    )
    assert load_user_model(f"{model}:f", 1).n == 1
    assert "helpers" not in sys.modules and "helpers.sub" not in sys.modules
