"""Your own Lyapunov candidate: its exact derivative along a closed loop, and a search for where it fails.

A candidate is a function ``V(ops, t, phi, dphi, W, ref, model) -> scalar`` in a Python file, written with the
backend ``ops`` (:mod:`assc_verify.control.ops`): ``ref`` is (phi_d, dphi_d, ddphi_d) at t, ``W`` the law's
adaptive weights (empty for a fixed law) and ``model(phi, dphi)`` the nominal (M, C, G, F).  Along the closed
loop of a law (a built-in one or a user's, :mod:`assc_verify.control.user`) on a robot's model, without
disturbance,

    M ddphi = tau - C dphi - G - F,   dW/dt = the law's weight rate,
    dV/dt = dV/dt|_explicit + grad_x V . (dphi, ddphi, dW/dt),   x = (phi, dphi, W),

is CasADi's exact derivative of the candidate's own expression.  hypothesis then searches a stated region (a
box of the state and of t, optionally outside a ball of the tracking error e = phi_d - phi) for a state
where dV/dt > 0, pushing dV/dt up (``hypothesis.target``) and shrinking what it finds.  dV/dt is computed in
double precision, then a state counts only where the same expression evaluated on arb balls (outward rounding,
:mod:`assc_verify.certify.interval`) at that state is above 0, so that a derivative that is not positive in
exact arithmetic (dV/dt = -dq^T Kd dq at a tiny dq, whose damping torque is lost against G in doubles) is not
reported for its rounding.  The reference is the robot's own path, or a set point.

Where the search finds nothing, that is a search, not a proof: :func:`certify_decrease` is the proof, the
certified branch and bound of :mod:`assc_verify.certify` on the same expression over the whole region (practical
for a few coordinates: a fixed configuration's rates, a narrow box of angles).
"""

from assc_verify.stability.candidate.certify import CertifiedDecrease, certify_decrease
from assc_verify.stability.candidate.plane import rate_plane
from assc_verify.stability.candidate.search import (
    ROUNDING,
    CandidateResult,
    Region,
    candidate_function,
    derivative_function,
    load_candidate,
    search_decrease,
)

__all__ = [
    "ROUNDING",
    "CandidateResult",
    "CertifiedDecrease",
    "Region",
    "candidate_function",
    "certify_decrease",
    "derivative_function",
    "load_candidate",
    "rate_plane",
    "search_decrease",
]
