"""The paper's ASSC written again by a user, through the public interface a built-in law uses.

    assc-verify simulate --controller docs/examples/controllers/my_assc.py:MyASSC --duration 50

Eqs. (2), (3), (7), (9) and (11) of the paper with its gains (``ASSCGains``, the defaults of Sec. 3.1), its
RBF network (``rbf`` over the broadcast ``CENTRES``) and its fuzzy gain (``ops.fuzzy``).  The tests run it on
the paper's scenario and find the built-in ASSC's run to 1e-12 rad.
"""

from dataclasses import dataclass, field
from typing import ClassVar

from assc_verify.control import CENTRES, Controller, rbf
from assc_verify.control.laws import ASSCGains, LawOutput


@dataclass(frozen=True)
class MyASSC(Controller):
    name: ClassVar[str] = "my_assc"
    signals: ClassVar[tuple[str, ...]] = ("s", "beta", "psi_hat", "z", "dz")
    surface_gain_field: ClassVar[str] = "L2"
    weights_per_joint: ClassVar[int] = len(CENTRES)
    description: ClassVar[str] = "a user's copy of the paper's ASSC"
    gains: ASSCGains = field(default_factory=ASSCGains)

    def law(self, ops, g, phi, dphi, ref, W, p_nominal):
        phid, dphid, ddphid = ref
        e, de = phid - phi, dphid - dphi
        z = e + g.L1 * (e - ops.roll(e))  # eq. (2): the synchronisation error [e1 - e2, ..., en - e1]
        dz = de + g.L1 * (de - ops.roll(de))
        s = de + g.L2 * z  # eq. (3)
        h = rbf(ops, ops.cat([z, dz, phid, dphid, ddphid]), CENTRES, g.b)
        Wm = ops.reshape(W, (len(CENTRES), phi.shape[0]))
        psi_hat = ops.mtv(Wm, h)  # eq. (7)
        s_norm = ops.sqrt(ops.dot(s, s))
        beta = ops.fuzzy(self.fuzzy, s_norm, g.K1, g.K2)
        tau = psi_hat + g.K * s + beta * ops.sign(s)  # eq. (9)
        dW = g.F * ops.outer(h, s) - g.k * g.F * s_norm * Wm  # eq. (11)
        return LawOutput(tau, ops.flat(dW), {"s": s, "beta": beta, "psi_hat": psi_hat, "z": z, "dz": dz})
