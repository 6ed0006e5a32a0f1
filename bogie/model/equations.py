"""The compiled right-hand side of the 7-DOF bogie (``docs/model.md`` sections 2 to 6).

``bogie_rhs_generic`` is written once for real and complex states: the real specialisation is
the vector field, the complex one serves complex-step differentiation (Squire & Trapp 1998,
Martins et al. 2003): ``J e_j = Im f(y + i h e_j) / h`` with ``h = 1e-30`` is the exact derivative
to rounding, with no subtraction and so no truncation-versus-cancellation trade-off (it is
equivalent to forward-mode automatic differentiation). Branches compare real parts, so at the
flange kink the derivative of the branch the real state lies in is taken.

State and parameter layouts: :mod:`bogie.model.layout`; parameters are read by name through
the generated :mod:`bogie.model.parameter_index` (``p[param.eta]``), the parameter vector
optionally followed by the integrator's two piece flags (flange contact of wheelset 1 and 2; see
:mod:`bogie.dynamics.rk`).
"""

from __future__ import annotations

import numpy as np
from numba import carray, njit

from bogie.dynamics.system import system_function
from bogie.model import parameter_index as param
from bogie.model.layout import STATE_NAMES as STATE_NAMES  # re-exported
from bogie.model.layout import VECTOR_LAYOUT as VECTOR_LAYOUT

COMPLEX_STEP = 1e-30
# Kept for importers: the length of the parameter vector (the integrator appends the two
# flange-contact piece flags) and the index of the spin-preload switch (1.0: the printed
# equations, 0.0: the variant).
N_PARAMETERS = param.SIZE
SPIN_PRELOAD = param.spin_preload


@njit(cache=True, inline="always", error_model="numpy")
def _flange_force(yw, k0, eta, flag):
    """Ft(yw): stiff spring beyond the clearance ``eta`` (docs/model.md section 4) [N].

    ``flag`` < 0: the piece follows the state; 0 or 1: the integrator's piece flag (1: in
    contact, ``yw^2 >= eta^2``), whose piece is continued smoothly a little past the kink.
    """
    contact = (yw.real * yw.real >= eta * eta) if flag < 0.0 else flag > 0.5
    if contact:
        return k0 * (yw - eta) if yw.real >= 0.0 else k0 * (yw + eta)
    return 0.0 * yw


@njit(cache=True, inline="always", error_model="numpy")
def _wheel_forces(s, yw, psw, dyw, dpsw, phw, dphw, V, Omega, p):
    """Track-axis forces of one wheel, ``s = +1`` left, ``-1`` right (docs/model.md sections 2
    to 4).

    Returns ``(FX, FY, MZ, Ny)``: longitudinal and lateral creep force [N], spin creep moment
    [N m] and lateral component of the normal force [N].
    """
    lam = p[param.lam]
    delta0 = p[param.delta0]
    eps0 = p[param.eps0]
    f11 = p[param.f11]
    f22 = p[param.f22]
    f23 = p[param.f23]
    f33 = p[param.f33]
    mu = p[param.mu]
    W = p[param.W]
    a0 = p[param.a0]
    r0 = p[param.r0]

    r = r0 + s * lam * yw
    delta = delta0 + s * eps0 * yw / a0
    cos_delta = np.cos(delta)
    sin_delta = np.sin(delta)
    xi_x = (V + psw * dyw + r * (psw * dphw - Omega) - s * a0 * dpsw) / V
    xi_y = (-V * psw + dyw + r * dphw) / (V * cos_delta)
    xi_sp = (-s * (Omega - psw * dphw) * sin_delta + dpsw * cos_delta) / V
    # The variant without spin preload takes away the constant part -s sin(delta0) / r0.
    xi_sp += (1.0 - p[param.spin_preload]) * s * np.sin(delta0) / r0
    Fx = -f11 * xi_x
    Fy = -f22 * xi_y - f23 * xi_sp
    Mz = f23 * xi_y - f33 * xi_sp

    # Shen-Hedrick-Elkins saturation; e(beta) written without dividing by beta.
    Nz = 0.5 * W
    gamma = delta + s * phw
    cos_gamma = np.cos(gamma)
    beta = np.sqrt(Fx * Fx + Fy * Fy) * cos_gamma / (mu * Nz)
    if beta.real <= 3.0:
        e = 1.0 - beta / 3.0 + beta * beta / 27.0
    else:
        e = 1.0 / beta
    Fx *= e
    Fy *= e
    Mz *= e

    cos_psw = np.cos(psw)
    sin_psw = np.sin(psw)
    FX = Fx * cos_psw - Fy * cos_gamma * sin_psw
    FY = Fx * sin_psw + Fy * cos_gamma * cos_psw
    MZ = Mz * cos_gamma
    Ny = -s * Nz * np.tan(gamma)
    return FX, FY, MZ, Ny


@njit(cache=True, error_model="numpy")
def bogie_rhs_generic(y, p, out):
    """Write ``dy/dt`` of the bogie into ``out`` (docs/model.md section 6). ``y``, ``out``:
    (14,)."""
    V = p[param.V]
    sigma = p[param.sigma]
    k0 = p[param.k0]
    eta = p[param.eta]
    a0 = p[param.a0]
    r0 = p[param.r0]
    mw = p[param.mw]
    iwz = p[param.iwz]
    iwy = p[param.iwy]
    mt = p[param.mt]
    itx = p[param.itx]
    itz = p[param.itz]
    kpx = p[param.kpx]
    kpy = p[param.kpy]
    kpz = p[param.kpz]
    cpx = p[param.cpx]
    cpy = p[param.cpy]
    cpz = p[param.cpz]
    ksx = p[param.ksx]
    ksy = p[param.ksy]
    ksz = p[param.ksz]
    csx = p[param.csx]
    csy = p[param.csy]
    csz = p[param.csz]
    dw = p[param.dw]
    ds = p[param.ds]
    lt = p[param.lt]
    htw = p[param.htw]
    hbt = p[param.hbt]

    yt = y[4]
    pst = y[5]
    pht = y[6]
    dyt = y[11]
    dpst = y[12]
    dpht = y[13]
    Omega = V / r0

    # Secondary suspension (docs/model.md section 5).
    Fxt = 2.0 * ksx * ds * pst + 2.0 * csx * ds * dpst
    Fyt = 2.0 * ksy * (yt - hbt * pht) + 2.0 * csy * (dyt - hbt * dpht)
    Fzt = 2.0 * ksz * ds * pht + 2.0 * csz * ds * dpht

    sum_Fyf = 0.0 * yt
    diff_Fyf = 0.0 * yt
    sum_Fxf = 0.0 * yt
    sum_Fzf = 0.0 * yt
    for i in range(2):
        yw = y[i]
        psw = y[2 + i]
        dyw = y[7 + i]
        dpsw = y[9 + i]
        sign = 1.0 if i == 0 else -1.0  # upper sign for the leading wheelset
        phw = sigma * yw / a0
        dphw = sigma * dyw / a0

        Fxf = 2.0 * kpx * dw * (psw - pst) + 2.0 * cpx * dw * (dpsw - dpst)
        Fyf = 2.0 * kpy * (yw - yt - sign * lt * pst - htw * pht) + 2.0 * cpy * (
            dyw - dyt - sign * lt * dpst - htw * dpht
        )
        Fzf = 2.0 * kpz * dw * (phw - pht) + 2.0 * cpz * dw * (dphw - dpht)

        FX_l, FY_l, MZ_l, Ny_l = _wheel_forces(1.0, yw, psw, dyw, dpsw, phw, dphw, V, Omega, p)
        FX_r, FY_r, MZ_r, Ny_r = _wheel_forces(-1.0, yw, psw, dyw, dpsw, phw, dphw, V, Omega, p)

        out[i] = dyw
        out[2 + i] = dpsw
        flag = p[param.SIZE + i] if p.size > param.SIZE else -1.0
        Ft = _flange_force(yw, k0, eta, flag)
        out[7 + i] = (-Fyf + FY_l + FY_r + Ny_l + Ny_r - Ft) / mw
        out[9 + i] = (
            -dw * Fxf
            + a0 * (FX_r - FX_l)
            + a0 * psw * (FY_r + Ny_r - FY_l - Ny_l)
            + MZ_l
            + MZ_r
            - iwy * dphw * Omega
        ) / iwz

        sum_Fyf += Fyf
        diff_Fyf += sign * Fyf
        sum_Fxf += Fxf
        sum_Fzf += Fzf

    out[4] = dyt
    out[5] = dpst
    out[6] = dpht
    out[11] = (sum_Fyf - Fyt) / mt
    out[12] = (lt * diff_Fyf + dw * sum_Fxf - ds * Fxt) / itz
    out[13] = (htw * sum_Fyf + dw * sum_Fzf + hbt * Fyt - ds * Fzt) / itx


@njit(cache=True, error_model="numpy")
def bogie_jacobian_complex_step_generic(y, p, out):
    """Write ``df/dy`` (14, 14) into ``out`` by complex-step differentiation (the reference of
    the analytic Jacobian in :mod:`bogie.model.derivatives`)."""
    n = y.size
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(n):
        for i in range(n):
            shifted[i] = y[i]
        shifted[j] += 1j * COMPLEX_STEP
        bogie_rhs_generic(shifted, p, value)
        for i in range(n):
            out[i, j] = value[i].imag / COMPLEX_STEP


@njit(cache=True, error_model="numpy")
def bogie_variational_complex_step_generic(y, p, out):
    """First-variation system: ``y = [x, v_1..v_k]`` -> ``[f(x), J v_1, ..., J v_k]``, each
    directional derivative by one complex-step evaluation (exact to rounding)."""
    n = 14
    k = y.size // n - 1
    bogie_rhs_generic(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(k):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1j * COMPLEX_STEP * y[start + i]
        bogie_rhs_generic(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / COMPLEX_STEP


@njit(cache=True, error_model="numpy")
def bogie_switches_generic(y, p, out):
    """Switching functions ``yw_i^2 - eta^2``: zero exactly at the flange kinks ``|yw_i| = eta``."""
    eta = p[param.eta]
    out[0] = y[0] * y[0] - eta * eta
    out[1] = y[1] * y[1] - eta * eta


# The engine's entry points: cfuncs typed by signature (see bogie.dynamics.system).
@system_function
def bogie_rhs(n, y, n_p, p, out):
    bogie_rhs_generic(carray(y, n), carray(p, n_p), carray(out, n))


@system_function
def bogie_jacobian_complex_step(n, y, n_p, p, out):
    bogie_jacobian_complex_step_generic(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@system_function
def bogie_variational_complex_step(n, y, n_p, p, out):
    bogie_variational_complex_step_generic(carray(y, n), carray(p, n_p), carray(out, n))


@system_function
def bogie_switches(n, y, n_p, p, out):
    bogie_switches_generic(carray(y, n), carray(p, n_p), carray(out, 2))
