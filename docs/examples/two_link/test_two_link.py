"""A user's test file for their own robot model and controller, with the assc_verify pytest plugin.

    pytest docs/examples/two_link/test_two_link.py

The closed form is the two-link planar arm of Spong, Hutchinson and Vidyasagar (2006), Ch. 7
(two_link_planar.py beside this file), checked against its URDF; the law is PD plus gravity
(docs/examples/controllers/pd_gravity.py), with the Takegaki-Arimoto energy as its Lyapunov function.
"""

from pathlib import Path

import pytest
from hypothesis import given, settings

from assc_verify.plugins import resolve
from assc_verify.stability.candidate import Region
from assc_verify.testing import (
    assert_christoffel,
    assert_decreases,
    assert_matches_urdf,
    assert_physically_consistent,
    assert_skew_symmetric,
    joint_states,
)

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
URDF = ROOT / "urdf" / "two_link_planar.urdf"
MODEL = f"{HERE / 'two_link_planar.py'}:dynamics"
LAWS = ROOT / "docs" / "examples" / "controllers"


def test_the_closed_form_is_the_urdfs_rigid_body_model():
    assert_physically_consistent(URDF)
    assert_matches_urdf(MODEL, URDF)
    assert_skew_symmetric(MODEL, URDF)
    assert_christoffel(MODEL, URDF)


@pytest.mark.parametrize("robot", [str(URDF)], indirect=True)  # the plugin's robot fixture, on this URDF
def test_pd_plus_gravity_decreases_the_energy(robot):
    law, energy = f"{LAWS / 'pd_gravity.py'}:pd_gravity", f"{LAWS / 'lyapunov.py'}:energy"
    assert_decreases(law, energy, robot, setpoint=[0.5, 0.3])


TWO_LINK = resolve(str(URDF))


def test_the_decrease_is_certified_at_a_configuration_for_rates_outside_a_ball():
    # a proof, not a search: the interval branch and bound over |dq_i| <= 2 rad/s, ||dq|| >= 0.1 rad/s
    region = Region((1.2, -0.7), (1.2, -0.7), rate=2.0, t_max=0.0, outside_rate=0.1)
    law, energy = f"{LAWS / 'pd_gravity.py'}:pd_gravity", f"{LAWS / 'lyapunov.py'}:energy"
    assert_decreases(law, energy, TWO_LINK, region, setpoint=[0.5, 0.3], certify=True)


@settings(max_examples=50, deadline=None)
@given(state=joint_states(TWO_LINK, rate=2.0))
def test_the_strategy_stays_inside_the_joint_limits(state):
    q, dq = state
    assert all(TWO_LINK.lower <= q) and all(q <= TWO_LINK.upper) and all(abs(dq) <= 2.0)
