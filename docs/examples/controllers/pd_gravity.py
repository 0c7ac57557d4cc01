"""PD plus gravity compensation, in one file, as a user writes a law of their own.

    assc-verify simulate --controller docs/examples/controllers/pd_gravity.py:pd_gravity --duration 5

tau = Kp (phi_d - phi) + Kd (dphi_d - dphi) + G(phi), with G from the nominal model (Takegaki and Arimoto,
1981: with a constant reference this regulates to it).  Written with ``ops`` (``ops.mv``, the backend's
arithmetic), so it runs in both engines; the gains are fixed here (a function law has none of its own).
"""

KP, KD = 20.0, 2.0  # [N m/rad], [N m s/rad]


def pd_gravity(ops, phi, dphi, ref, model):
    phid, dphid, _ = ref
    _, _, G, _ = model(phi, dphi)
    return KP * (phid - phi) + KD * (dphid - dphi) + G
