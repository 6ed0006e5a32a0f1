"""A plain NumPy implementation of the bogie vector field, written independently of
:mod:`bogie.model.equations` to check it (tests, the scipy comparison of the benchmarks).

It follows ``docs/model.md`` literally, term by term, with both wheels of a wheelset handled at
once as arrays over the side index (left, right) and both wheelsets as arrays over the axle
index; it favours readability over speed.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from bogie.model.params import BogieParams

SIDES = np.array([1.0, -1.0])  # left takes the upper sign, right the lower
AXLES = np.array([1.0, -1.0])  # wheelset 1 takes the upper sign, wheelset 2 the lower


def saturation(beta: NDArray[np.float64]) -> NDArray[np.float64]:
    """Shen-Hedrick-Elkins reduction factor e(beta) (docs/model.md section 3)."""
    beta = np.asarray(beta, dtype=float)
    small = 1.0 - beta / 3.0 + beta**2 / 27.0
    with np.errstate(divide="ignore"):
        large = 1.0 / beta
    return np.where(beta <= 3.0, small, large)


def flange_force(yw: NDArray[np.float64], k0: float, eta: float) -> NDArray[np.float64]:
    """Ft(yw) of docs/model.md section 4 [N]."""
    return k0 * (np.maximum(yw - eta, 0.0) + np.minimum(yw + eta, 0.0))


def wheelset_contact(
    q: BogieParams, V: float, yw: float, psw: float, dyw: float, dpsw: float
) -> dict[str, NDArray[np.float64]]:
    """Track-axis contact forces on the left and right wheel of one wheelset.

    Returns arrays of shape (2,) (left, right): ``FX``, ``FY`` [N], ``MZ`` [N m], ``Ny`` [N], and
    the saturation measure ``beta`` [-].
    """
    s = SIDES
    r = q.r0 + s * q.lam * yw
    delta = q.delta0 + s * q.eps0 * yw / q.a0
    phw = q.sigma * yw / q.a0
    dphw = q.sigma * dyw / q.a0
    omega = V / q.r0

    xi_x = (V + psw * dyw + r * (psw * dphw - omega) - s * q.a0 * dpsw) / V
    xi_y = (-V * psw + dyw + r * dphw) / (V * np.cos(delta))
    xi_sp = (-s * (omega - psw * dphw) * np.sin(delta) + dpsw * np.cos(delta)) / V
    if not q.spin_preload:  # the variant of docs/model.md section 7
        xi_sp = xi_sp + s * np.sin(q.delta0) / q.r0
    creep_x = -q.f11 * xi_x
    creep_y = -q.f22 * xi_y - q.f23 * xi_sp
    spin_moment = q.f23 * xi_y - q.f33 * xi_sp

    Nz = q.W / 2.0
    contact_roll = delta + s * phw
    normal = Nz / np.cos(contact_roll)
    beta = np.hypot(creep_x, creep_y) / (q.mu * normal)
    e = saturation(beta)
    Fx, Fy, Mz = e * creep_x, e * creep_y, e * spin_moment

    return {
        "FX": Fx * np.cos(psw) - Fy * np.cos(contact_roll) * np.sin(psw),
        "FY": Fx * np.sin(psw) + Fy * np.cos(contact_roll) * np.cos(psw),
        "MZ": Mz * np.cos(contact_roll),
        "Ny": -s * Nz * np.tan(delta + s * phw),
        "beta": beta,
    }


def reference_rhs(y: NDArray[np.float64], V: float, q: BogieParams) -> NDArray[np.float64]:
    """dy/dt of the bogie, shape (14,), from the equations of docs/model.md (sections 2 to 6)."""
    y = np.asarray(y, dtype=float)
    yw, psw, (yt, pst, pht) = y[0:2], y[2:4], y[4:7]
    dyw, dpsw, (dyt, dpst, dpht) = y[7:9], y[9:11], y[11:14]
    phw = q.sigma * yw / q.a0
    dphw = q.sigma * dyw / q.a0
    a = AXLES

    Fxf = 2 * q.kpx * q.dw * (psw - pst) + 2 * q.cpx * q.dw * (dpsw - dpst)
    Fyf = 2 * q.kpy * (yw - yt - a * q.lt * pst - q.htw * pht) + 2 * q.cpy * (
        dyw - dyt - a * q.lt * dpst - q.htw * dpht
    )
    Fzf = 2 * q.kpz * q.dw * (phw - pht) + 2 * q.cpz * q.dw * (dphw - dpht)
    Fxt = 2 * q.ksx * q.ds * pst + 2 * q.csx * q.ds * dpst
    Fyt = 2 * q.ksy * (yt - q.hbt * pht) + 2 * q.csy * (dyt - q.hbt * dpht)
    Fzt = 2 * q.ksz * q.ds * pht + 2 * q.csz * q.ds * dpht

    ddyw = np.empty(2)
    ddpsw = np.empty(2)
    for i in range(2):
        c = wheelset_contact(q, V, yw[i], psw[i], dyw[i], dpsw[i])
        (FX_l, FX_r), (FY_l, FY_r) = c["FX"], c["FY"]
        (MZ_l, MZ_r), (Ny_l, Ny_r) = c["MZ"], c["Ny"]
        ddyw[i] = (-Fyf[i] + FY_l + FY_r + Ny_l + Ny_r - flange_force(yw[i], q.k0, q.eta)) / q.mw
        ddpsw[i] = (
            -q.dw * Fxf[i]
            + q.a0 * (FX_r - FX_l)
            + q.a0 * psw[i] * (FY_r + Ny_r - FY_l - Ny_l)
            + MZ_l
            + MZ_r
            - q.iwy * dphw[i] * (V / q.r0)
        ) / q.iwz

    ddyt = (Fyf.sum() - Fyt) / q.mt
    ddpst = (q.lt * (Fyf[0] - Fyf[1]) + q.dw * Fxf.sum() - q.ds * Fxt) / q.itz
    ddpht = (q.htw * Fyf.sum() + q.dw * Fzf.sum() + q.hbt * Fyt - q.ds * Fzt) / q.itx
    return np.concatenate([dyw, dpsw, [dyt, dpst, dpht], ddyw, ddpsw, [ddyt, ddpst, ddpht]])
