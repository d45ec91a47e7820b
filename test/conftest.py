"""Shared fixtures: paths and a small reference quadrature of the distributed model."""
import os
import sys

import numpy as np
import pytest
from scipy.integrate import quad

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

from lugre_estimator import tyre  # noqa: E402
from lugre_estimator.params import TyreParams  # noqa: E402


def quadrature_steady_state(vrx, vry, wr, fz, tp: TyreParams, theta=1.0):
    """(Fx, Fy, Mz), INTERFACE.md signs, by direct quadrature of eqs. (33)-(36), (37).

    Independent of the closed forms: z_ss(zeta) = C1 (1 - exp(-zeta / C2)) from (33)-(34)
    with C0 of (27), integrated against the trapezoidal load piece by piece.
    """
    shape = tyre.load_shape(tp)
    cx, cy = (float(c) for c in tyre.c0(vrx, vry, tp, theta))
    res = []
    for vr, c, s0, s2 in ((vrx, cx, tp.sigma0_x, tp.sigma2_x),
                          (vry, cy, tp.sigma0_y, tp.sigma2_y)):
        C1, C2 = vr / c, wr / c

        def mu(z):
            return s0 * C1 * (-np.expm1(-z / C2)) + s2 * vr

        kw = dict(points=[shape.zeta_l, shape.zeta_r], epsabs=0.0, epsrel=1e-13, limit=400)
        F = quad(lambda z: mu(z) * shape.density(z) * fz, 0.0, shape.L, **kw)[0]
        res.append(F)   # = -(35): the road's force on the tyre
        if vr is vry:
            M = quad(lambda z: mu(z) * shape.density(z) * fz * (shape.L / 2 - z), 0.0, shape.L,
                     **kw)[0]   # (36)
    return np.array([res[0], res[1], M])


@pytest.fixture
def table2():
    return TyreParams()


@pytest.fixture
def root():
    return ROOT
