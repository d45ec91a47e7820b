"""Re-identification of Table 3 (torsional parameters) by fitting eq. (76) to eq. (75).

Velenis et al. 2005, section 6: at v = omega = 0 with a constant steering rate phi_dot the
distributed model (uniform load) gives the moment (75); the lumped torsional model gives
(76). Table 3's numbers were lost in the text ("0.760.910741"); this module repeats the
paper's least-squares identification of mu_kz, mu_sz, sigma_2z, phi_dot_s and beta.

Units: (76) normalises the moment by Fn L, so mu_kz and mu_sz are moments per (Fn L).
(75) tends to -mu_ky Fn L / 4 for fast rotation and to -mu_sy Fn L / 4 for slow rotation,
so a consistent fit gives mu_kz ~ mu_ky / 4 and mu_sz <= mu_sy / 4: the table's
0.76 and 0.91 can only be magnitudes in units of Fn L / 4 (0.76 ~ mu_ky = 0.75), which
(76) as printed does not use.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import least_squares

from .params import TyreParams
from .tyre import distributed_torsion_steady_state, torsional_steady_state

#: Steering rates of the fit, rad/s (the paper does not state its range; Fig. 10 shows
#: the transition, which (75) places around 2 v_s / L ~ 50 rad/s).
FIT_RATES = np.linspace(0.5, 400.0, 400)


def fit_torsion(tp: TyreParams | None = None, rates=FIT_RATES, fz: float = 2000.0):
    """Least-squares fit of (76) to (75). Returns (fitted TyreParams, rms error in N m)."""
    tp = tp or TyreParams()
    target = distributed_torsion_steady_state(rates, fz, tp)

    def model(x):
        mk, dms, s2, ps, beta = x
        trial = dataclasses.replace(tp, mu_k_z=mk, mu_s_z=mk + dms, sigma2_z=s2,
                                    spin_velocity=ps, spin_exponent=beta)
        return torsional_steady_state(rates, fz, trial)

    x0 = [tp.mu_k_y / 4, (tp.mu_s_y - tp.mu_k_y) / 4, 0.0, 60.0, 1.0]
    res = least_squares(lambda x: model(x) - target, x0,
                        bounds=([1e-4, 0.0, 0.0, 1.0, 0.2], [5.0, 5.0, 1.0, 1e4, 5.0]),
                        x_scale=[0.1, 0.1, 1e-3, 10.0, 0.1], xtol=1e-14, ftol=1e-14)
    mk, dms, s2, ps, beta = res.x
    fitted = dataclasses.replace(tp, mu_k_z=float(mk), mu_s_z=float(mk + dms),
                                 sigma2_z=float(s2), spin_velocity=float(ps),
                                 spin_exponent=float(beta))
    rms = float(np.sqrt(np.mean(res.fun ** 2)))
    return fitted, rms


if __name__ == '__main__':
    fitted, rms = fit_torsion()
    print(f'mu_kz = {fitted.mu_k_z:.4f}  mu_sz = {fitted.mu_s_z:.4f}  '
          f'sigma_2z = {fitted.sigma2_z:.3g}  phi_dot_s = {fitted.spin_velocity:.2f} rad/s  '
          f'beta = {fitted.spin_exponent:.3f}  (rms {rms:.3f} N m at Fn = 2000 N)')
