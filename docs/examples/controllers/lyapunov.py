"""Two Lyapunov candidates for PD plus gravity compensation regulating to a set point (pd_gravity.py).

    assc-verify stability --controller docs/examples/controllers/pd_gravity.py:pd_gravity \
        --lyapunov docs/examples/controllers/lyapunov.py:energy --robot urdf/two_link_planar.urdf --setpoint 0.5,0.3

* ``energy``: the kinetic energy plus the proportional term's potential, V = dq^T M dq / 2 + Kp |e|^2 / 2
  (Takegaki and Arimoto, 1981).  Along the closed loop dV/dt = -Kd |dq|^2 (C is the Christoffel matrix, so
  dM/dt - 2C is skew): never positive, and the search finds no state where it is.
* ``potential_only``: Kp |e|^2 / 2 alone; dV/dt = -Kp e^T dq, positive wherever the arm moves away from the
  set point, and the search finds such a state.
"""

KP = 20.0  # [N m/rad], as in pd_gravity.py


def energy(ops, t, phi, dphi, W, ref, model):
    M = model(phi, dphi)[0]
    e = ref[0] - phi
    return 0.5 * ops.dot(dphi, ops.mv(M, dphi)) + 0.5 * KP * ops.dot(e, e)


def potential_only(ops, t, phi, dphi, W, ref, model):
    e = ref[0] - phi
    return 0.5 * KP * ops.dot(e, e)
