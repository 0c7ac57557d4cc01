"""A law written with NumPy itself instead of ``ops``: it runs on the reference engine only.

    assc-verify simulate --controller docs/examples/controllers/numpy_only.py:saturated_pd --duration 1

``np.tanh`` cannot take CasADi symbols, so the compiled engine cannot build it; the command line says so in
one line and takes the reference engine.
"""

import numpy as np


def saturated_pd(ops, phi, dphi, ref, model):
    phid, dphid, _ = ref
    _, _, G, _ = model(phi, dphi)
    return 2.0 * np.tanh(10.0 * (phid - phi)) + 2.0 * (dphid - dphi) + G
