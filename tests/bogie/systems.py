"""Small compiled systems with known answers, for testing the generic engine.

Each is an ``njit`` kernel on arrays and a ``cfunc`` of ``SYSTEM_FUNCTION`` viewing the raw
pointers as arrays, the way every system is written.
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, cfunc, njit

from bogie.dynamics.system import SYSTEM_FUNCTION, System


@njit(cache=True)
def _oscillator(y, p, out):  # type: ignore[no-untyped-def]
    """x' = v, v' = -w^2 x (p = [w]): x = cos(w t) from (1, 0)."""
    out[0] = y[1]
    out[1] = -p[0] * p[0] * y[0]


@njit(cache=True)
def _oscillator_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    out[0, 0] = 0.0
    out[0, 1] = 1.0
    out[1, 0] = -p[0] * p[0]
    out[1, 1] = 0.0


@njit(cache=True)
def _linear(y, p, out):  # type: ignore[no-untyped-def]
    """y' = M y with M = p.reshape(n, n), n = len(y)."""
    n = y.size
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += p[i * n + j] * y[j]
        out[i] = acc


@njit(cache=True)
def _linear_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    n = y.size
    for i in range(n):
        for j in range(n):
            out[i, j] = p[i * n + j]


@njit(cache=True)
def _stop(y, p, out):  # type: ignore[no-untyped-def]
    """x' = v, v' = -x - K (x - 1)_+ (p = [K]): an oscillator hitting a stiff stop at x = 1,
    a kink of f at x = 1 like the bogie's flange."""
    out[0] = y[1]
    # The piece: the integrator's flag p[1] when given, else the state.
    touching = p[1] > 0.5 if p.size > 1 else y[0] > 1.0
    force = p[0] * (y[0] - 1.0) if touching else 0.0
    out[1] = -y[0] - force


@njit(cache=True)
def _stop_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    out[0, 0] = 0.0
    out[0, 1] = 1.0
    touching = p[1] > 0.5 if p.size > 1 else y[0] > 1.0
    out[1, 0] = -1.0 - (p[0] if touching else 0.0)
    out[1, 1] = 0.0


@njit(cache=True)
def _blowup(y, p, out):  # type: ignore[no-untyped-def]
    """y' = y^2: from y(0) = 1 the solution 1 / (1 - t) is singular at t = 1."""
    out[0] = y[0] * y[0]


@njit(cache=True)
def _sqrt(y, p, out):  # type: ignore[no-untyped-def]
    """x' = -1, y' = sqrt(x): the vector field is NaN once x < 0 (from x(0) = 1, at t > 1)."""
    out[0] = -1.0
    out[1] = np.sqrt(y[0])


@njit(cache=True)
def _lorenz(y, p, out):  # type: ignore[no-untyped-def]
    """Lorenz system, p = [sigma, rho, beta]."""
    out[0] = p[0] * (y[1] - y[0])
    out[1] = y[0] * (p[1] - y[2]) - y[1]
    out[2] = y[0] * y[1] - p[2] * y[2]


@njit(cache=True)
def _lorenz_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    out[0, 0] = -p[0]
    out[0, 1] = p[0]
    out[0, 2] = 0.0
    out[1, 0] = p[1] - y[2]
    out[1, 1] = -1.0
    out[1, 2] = -y[0]
    out[2, 0] = y[1]
    out[2, 1] = y[0]
    out[2, 2] = -p[2]


@cfunc(SYSTEM_FUNCTION, cache=True)
def oscillator_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _oscillator(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def oscillator_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _oscillator_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def linear_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _linear(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def linear_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _linear_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def stop_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _stop(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def stop_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _stop_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def stop_switches(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    out[0] = y[0] - 1.0


@cfunc(SYSTEM_FUNCTION, cache=True)
def blowup_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _blowup(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def sqrt_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _sqrt(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def lorenz_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _lorenz(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def lorenz_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _lorenz_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


OSCILLATOR = System(
    name="oscillator",
    state_names=("x", "v"),
    rhs=oscillator_rhs,
    jacobian=oscillator_jacobian,
    symmetry=-np.eye(2),
)


STOP = System(
    name="stop",
    state_names=("x", "v"),
    rhs=stop_rhs,
    jacobian=stop_jacobian,
    switches=stop_switches,
    n_switches=1,
)
BLOWUP = System(name="blowup", state_names=("y",), rhs=blowup_rhs)
SQRT = System(name="sqrt", state_names=("x", "y"), rhs=sqrt_rhs)


@njit(cache=True)
def _symmetry_breaker(y, p, out):  # type: ignore[no-untyped-def]
    """A limit cycle of radius 1 about (z, 0) in the (x, w) plane, with z' = mu z - z^3.

    State (x, w, z), p = [mu]; u = x - z. Odd in y, so R = -I maps solutions to solutions. For
    mu < 0 the cycle is centred (symmetric: its points at w = 0 are x = +1 and -1); for mu > 0
    a pitchfork moves it to z = +-sqrt(mu), x = z +- 1: asymmetric, with R(Sigma2) - Sigma1 = -2z
    in x. Symmetry breaks exactly at mu = 0.

    With a second parameter q (p = [mu, q]), z' = (mu - q^2 w^2) z - z^3: on the centred cycle
    (w = cos t) z's multiplier over a period is exp(2 pi (mu - q^2 / 2)), so the symmetry breaks
    exactly on the curve mu = q^2 / 2.
    """
    u = y[0] - y[2]
    w = y[1]
    r2 = u * u + w * w
    q2 = p[1] * p[1] if p.size > 1 else 0.0
    dz = (p[0] - q2 * w * w) * y[2] - y[2] ** 3
    out[0] = w + u * (1.0 - r2) + dz
    out[1] = -u + w * (1.0 - r2)
    out[2] = dz


@cfunc(SYSTEM_FUNCTION, cache=True)
def symmetry_breaker_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _symmetry_breaker(carray(y, n), carray(p, n_p), carray(out, n))


@njit(cache=True)
def _symmetry_breaker_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 3
    _symmetry_breaker(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _symmetry_breaker(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def symmetry_breaker_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _symmetry_breaker_variational(carray(y, n), carray(p, n_p), carray(out, n))


SYMMETRY_BREAKER = System(
    name="symmetry_breaker",
    state_names=("x", "w", "z"),
    rhs=symmetry_breaker_rhs,
    symmetry=-np.eye(3),
    variational=symmetry_breaker_variational,
    importable_as="tests.bogie.systems:SYMMETRY_BREAKER",
)


@njit(cache=True)
def _lorenz_variational(y, p, out):  # type: ignore[no-untyped-def]
    _lorenz(y[:3], p, out[:3])
    J = np.empty((3, 3))
    _lorenz_jacobian(y[:3], p, J)
    for j in range(y.size // 3 - 1):
        v = y[3 * (j + 1) : 3 * (j + 2)]
        out[3 * (j + 1) : 3 * (j + 2)] = J @ v


@cfunc(SYSTEM_FUNCTION, cache=True)
def lorenz_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _lorenz_variational(carray(y, n), carray(p, n_p), carray(out, n))


@njit(cache=True)
def _linear_variational(y, p, out):  # type: ignore[no-untyped-def]
    # n from p = M.ravel(): n*n entries; y = [x, v_1..v_k] all evolve with the same M.
    n = int(np.sqrt(p.size) + 0.5)
    for block in range(y.size // n):
        _linear(y[block * n : (block + 1) * n], p, out[block * n : (block + 1) * n])


@cfunc(SYSTEM_FUNCTION, cache=True)
def linear_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _linear_variational(carray(y, n), carray(p, n_p), carray(out, n))


def linear_system(n: int) -> System:
    return System(
        name=f"linear{n}",
        state_names=tuple(f"y{i}" for i in range(n)),
        rhs=linear_rhs,
        jacobian=linear_jacobian,
        symmetry=-np.eye(n),
        variational=linear_variational,
    )


LORENZ = System(
    name="lorenz",
    state_names=("x", "y", "z"),
    rhs=lorenz_rhs,
    jacobian=lorenz_jacobian,
    symmetry=np.diag([-1.0, -1.0, 1.0]),
    variational=lorenz_variational,
)


@njit(cache=True)
def _hopf_normal_form(y, p, out):  # type: ignore[no-untyped-def]
    """Hopf normal form, p = [mu, omega, a]: r' = mu r + a r^3, theta' = omega.

    Equilibrium 0 with eigenvalues mu +- i omega: a Hopf point at mu = 0, crossing speed 1.
    a < 0: supercritical (stable cycles r = sqrt(-mu / a) for mu > 0); a > 0: subcritical.
    """
    r2 = y[0] * y[0] + y[1] * y[1]
    out[0] = p[0] * y[0] - p[1] * y[1] + p[2] * r2 * y[0]
    out[1] = p[1] * y[0] + p[0] * y[1] + p[2] * r2 * y[1]


@njit(cache=True)
def _hopf_normal_form_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    x, z = y[0], y[1]
    r2 = x * x + z * z
    out[0, 0] = p[0] + p[2] * (r2 + 2 * x * x)
    out[0, 1] = -p[1] + p[2] * 2 * x * z
    out[1, 0] = p[1] + p[2] * 2 * x * z
    out[1, 1] = p[0] + p[2] * (r2 + 2 * z * z)


@cfunc(SYSTEM_FUNCTION, cache=True)
def hopf_normal_form_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _hopf_normal_form(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def hopf_normal_form_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _hopf_normal_form_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


HOPF_NORMAL_FORM = System(
    name="hopf_normal_form",
    state_names=("x", "y"),
    rhs=hopf_normal_form_rhs,
    jacobian=hopf_normal_form_jacobian,
    symmetry=-np.eye(2),
)


@njit(cache=True)
def _quintic_hopf(y, p, out):  # type: ignore[no-untyped-def]
    """r' = mu r + r^3 - r^5, theta' = omega (p = [mu, omega]): a subcritical Hopf point at
    mu = 0 whose unstable cycles (r^2 = (1 - sqrt(1 + 4 mu)) / 2) fold at mu = -1/4,
    r^2 = 1/2, into the stable ones (r^2 = (1 + sqrt(1 + 4 mu)) / 2)."""
    r2 = y[0] * y[0] + y[1] * y[1]
    g = p[0] + r2 - r2 * r2
    out[0] = g * y[0] - p[1] * y[1]
    out[1] = p[1] * y[0] + g * y[1]


@njit(cache=True)
def _quintic_hopf_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    x, z = y[0], y[1]
    r2 = x * x + z * z
    g = p[0] + r2 - r2 * r2
    dg = 1.0 - 2.0 * r2  # d g / d r2
    out[0, 0] = g + 2 * x * x * dg
    out[0, 1] = -p[1] + 2 * x * z * dg
    out[1, 0] = p[1] + 2 * x * z * dg
    out[1, 1] = g + 2 * z * z * dg


@njit(cache=True)
def _quintic_hopf_variational(y, p, out):  # type: ignore[no-untyped-def]
    _quintic_hopf(y[:2], p, out[:2])
    J = np.empty((2, 2))
    _quintic_hopf_jacobian(y[:2], p, J)
    for j in range(y.size // 2 - 1):
        out[2 * (j + 1) : 2 * (j + 2)] = J @ y[2 * (j + 1) : 2 * (j + 2)]


@cfunc(SYSTEM_FUNCTION, cache=True)
def quintic_hopf_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _quintic_hopf(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def quintic_hopf_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _quintic_hopf_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def quintic_hopf_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _quintic_hopf_variational(carray(y, n), carray(p, n_p), carray(out, n))


QUINTIC_HOPF = System(
    name="quintic_hopf",
    state_names=("x", "y"),
    rhs=quintic_hopf_rhs,
    jacobian=quintic_hopf_jacobian,
    symmetry=-np.eye(2),
    variational=quintic_hopf_variational,
)


@njit(cache=True)
def _twisted(y, p, out):  # type: ignore[no-untyped-def]
    """A cycle with known period doubling and Neimark-Sacker points, p = [mu, omega].

    (x, y): the unit circle, theta' = 1, period 2 pi. (u, v): a Moebius-band coordinate,
    w' = J w / 2 + R(theta/2) diag(mu, -1) R(-theta/2) w, so that in the frame turning with
    theta/2 it grows like exp(mu t) and after one turn it is mirrored: multiplier
    -exp(2 pi mu), through -1 at mu = 0 (period doubling). (a, b): w2' = (mu - 1/2) w2 +
    omega J w2: multipliers exp(2 pi (mu - 1/2 +- i omega)), through the unit circle as a
    complex pair at mu = 1/2 (Neimark-Sacker). The orbit itself does not depend on mu.
    """
    r2 = y[0] * y[0] + y[1] * y[1]
    r = np.sqrt(r2)
    c = y[0] / r
    s = y[1] / r
    out[0] = y[0] * (1.0 - r2) - y[1]
    out[1] = y[1] * (1.0 - r2) + y[0]
    mu = p[0]
    half_sum = 0.5 * (mu - 1.0)
    half_difference = 0.5 * (mu + 1.0)
    u = y[2]
    v = y[3]
    out[2] = -0.5 * v + half_sum * u + half_difference * (c * u + s * v)
    out[3] = 0.5 * u + half_sum * v + half_difference * (s * u - c * v)
    damping = mu - 0.5
    out[4] = damping * y[4] - p[1] * y[5]
    out[5] = p[1] * y[4] + damping * y[5]


@njit(cache=True)
def _twisted_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 6
    _twisted(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _twisted(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@njit(cache=True)
def _twisted_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    n = 6
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(n):
        for i in range(n):
            shifted[i] = y[i]
        shifted[j] += 1e-30j
        _twisted(shifted, p, value)
        for i in range(n):
            out[i, j] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def twisted_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _twisted(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def twisted_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _twisted_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def twisted_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _twisted_variational(carray(y, n), carray(p, n_p), carray(out, n))


# No symmetry: the Moebius coupling reads cos and sin of the angle, which R = -I flips.
TWISTED = System(
    name="twisted",
    state_names=("x", "y", "u", "v", "a", "b"),
    rhs=twisted_rhs,
    jacobian=twisted_jacobian,
    variational=twisted_variational,
)


@njit(cache=True)
def _halving_level(a, b, C, S, rate, growth):  # type: ignore[no-untyped-def]
    """One level of :data:`CASCADE`: ``w = (a, b)`` seen in a frame turning at ``rate`` whose
    angle is half that of ``(C, S) = (cos, sin)`` evolves as ``w_1' = growth(w) w_1 - w_1^3``,
    ``w_2' = -w_2`` (``growth`` without the cubic term); returns ``w'`` in fixed axes."""
    q2 = 0.5 * (1.0 + C) * a * a + S * a * b + 0.5 * (1.0 - C) * b * b  # (frame component 1)^2
    g = growth - q2
    da = -rate * b + 0.5 * (g - 1.0) * a + 0.5 * (g + 1.0) * (C * a + S * b)
    db = rate * a + 0.5 * (g - 1.0) * b + 0.5 * (g + 1.0) * (S * a - C * b)
    return da, db


@njit(cache=True)
def _cascade(y, p, out):  # type: ignore[no-untyped-def]
    """A period-doubling cascade at known parameter values, p = [mu, mu2, mu3].

    The unit circle (x, y) with theta' = 1 (period 2 pi), and three Moebius levels, each seen in
    a frame turning at half the angle of the level below (on its orbit): level k's first frame
    component obeys w' = (mu - mu_k) w - w^3, so after one period of the orbit below it is
    mirrored with multiplier -exp((mu - mu_k) P): a period doubling exactly at mu = mu_k
    (mu_1 = 0), whose doubled orbit has |w_k| = sqrt(mu - mu_k); the periods are 2 pi, 4 pi,
    8 pi, 16 pi. The frames of levels 2 and 3 read the angle of the level below from its
    state divided by its known amplitude (exact on its orbit; kept away from 0 below mu_k).
    """
    r = np.sqrt(y[0] * y[0] + y[1] * y[1])
    out[0] = y[0] * (1.0 - r * r) - y[1]
    out[1] = y[1] * (1.0 - r * r) + y[0]
    mu = p[0]
    C, S = y[0] / r, y[1] / r
    thresholds = (0.0, p[1], p[2])
    for k in range(3):
        a, b = y[2 + 2 * k], y[3 + 2 * k]
        da, db = _halving_level(a, b, C, S, 0.5 ** (k + 1), mu - thresholds[k])
        out[2 + 2 * k] = da
        out[3 + 2 * k] = db
        amplitude = np.sqrt(max(mu - thresholds[k], 1e-6))
        C, S = a / amplitude, b / amplitude


@njit(cache=True)
def _cascade_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 8
    _cascade(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _cascade(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def cascade_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _cascade(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def cascade_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _cascade_variational(carray(y, n), carray(p, n_p), carray(out, n))


CASCADE = System(
    name="cascade",
    state_names=("x", "y", "a1", "b1", "a2", "b2", "a3", "b3"),
    rhs=cascade_rhs,
    variational=cascade_variational,
)


@njit(cache=True)
def _grazer(y, p, out):  # type: ignore[no-untyped-def]
    """A Hopf normal form whose cycle (radius sqrt(mu)) meets stops at |x| = eta, p = [mu, K,
    eta] (+ the integrator's piece flag): x' = mu x - y - x r^2 - K (x -+ eta) beyond the
    stops, y' = x + mu y - y r^2. Odd (R = -I). The cycle grazes the stops at mu = eta^2
    exactly; below, it does not feel them."""
    x, z = y[0], y[1]
    r2 = x * x + z * z
    eta = p[2]
    touching = p[3] > 0.5 if p.size > 3 else x.real * x.real >= eta * eta
    stop = 0.0 * x
    if touching:
        stop = p[1] * (x - eta) if x.real >= 0.0 else p[1] * (x + eta)
    out[0] = p[0] * x - z - x * r2 - stop
    out[1] = x + p[0] * z - z * r2


@njit(cache=True)
def _grazer_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 2
    _grazer(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _grazer(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def grazer_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _grazer(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def grazer_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _grazer_variational(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def grazer_switches(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    out[0] = y[0] * y[0] - p[2] * p[2]


GRAZER = System(
    name="grazer",
    state_names=("x", "y"),
    rhs=grazer_rhs,
    switches=grazer_switches,
    n_switches=1,
    symmetry=-np.eye(2),
    variational=grazer_variational,
)


@njit(cache=True)
def _striker(y, p, out):  # type: ignore[no-untyped-def]
    """A damped oscillator between stiff stops at |x| = 1, driven by a stable unit cycle
    (c, s) = (cos t, sin t): state (c, s, x, v), p = [mu, K, gamma, b] (+ the integrator's piece
    flag). x'' + gamma x' + x = F - K (x -+ 1) beyond the stops, with F chosen so that the free
    response is x = mu (cos t + b cos 2t): for 0 < b < 1/4 it strikes the upper stop at t = 0
    (x = mu (1 + b)) and the lower one at t = pi (x = -mu (1 - b)), so the first contact
    begins at mu = 1 / (1 + b) exactly; the second grazes where the first is deep."""
    c, s, x, v = y[0], y[1], y[2], y[3]
    mu, gamma, b = p[0], p[2], p[3]
    r2 = c * c + s * s
    touching = p[4] > 0.5 if p.size > 4 else x * x >= 1.0
    stop = 0.0
    if touching:
        stop = p[1] * (x - 1.0) if x >= 0.0 else p[1] * (x + 1.0)
    force = mu * (-3.0 * b * (c * c - s * s) - gamma * s * (1.0 + 4.0 * b * c))
    out[0] = c * (1.0 - r2) - s
    out[1] = s * (1.0 - r2) + c
    out[2] = v
    out[3] = -x - gamma * v + force - stop


@njit(cache=True)
def _striker_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    c, s, x = y[0], y[1], y[2]
    mu, gamma, b = p[0], p[2], p[3]
    r2 = c * c + s * s
    touching = p[4] > 0.5 if p.size > 4 else x * x >= 1.0
    out[:, :] = 0.0
    out[0, 0] = 1.0 - r2 - 2.0 * c * c
    out[0, 1] = -2.0 * c * s - 1.0
    out[1, 0] = -2.0 * c * s + 1.0
    out[1, 1] = 1.0 - r2 - 2.0 * s * s
    out[2, 3] = 1.0
    out[3, 0] = mu * (-6.0 * b * c - 4.0 * b * gamma * s)
    out[3, 1] = mu * (6.0 * b * s - gamma * (1.0 + 4.0 * b * c))
    out[3, 2] = -1.0 - (p[1] if touching else 0.0)
    out[3, 3] = -gamma


@njit(cache=True)
def _striker_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 4
    _striker(y[:n], p, out[:n])
    J = np.empty((n, n))
    _striker_jacobian(y[:n], p, J)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        out[start : start + n] = J @ y[start : start + n]


@cfunc(SYSTEM_FUNCTION, cache=True)
def striker_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _striker(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def striker_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _striker_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def striker_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _striker_variational(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def striker_switches(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    out[0] = y[2] * y[2] - 1.0


STRIKER = System(
    name="striker",
    state_names=("c", "s", "x", "v"),
    rhs=striker_rhs,
    jacobian=striker_jacobian,
    switches=striker_switches,
    n_switches=1,
    switch_names=("stops (x^2 - 1)",),
    switch_sides=(2,),  # x: +1 the upper stop, -1 the lower
    variational=striker_variational,
)


@njit(cache=True)
def _bautin(y, p, out):  # type: ignore[no-untyped-def]
    """The Bautin normal form z' = (b1 + i w) z + b2 z |z|^2 - z |z|^4, z = x + i y, with the
    Hopf rate b1 = (1 - c) p[0] + c (p[0]^2 + p[1]^2 - 1) (c = p[3]: 0 for the normal form;
    1 makes the Hopf curve the unit circle, which turns back in both parameters),
    b2 = p[1], w = p[2]. The origin is the equilibrium; its Hopf curve is b1 = 0, first
    Lyapunov coefficient 2 b2 / w (generalised Hopf at b2 = 0)."""
    r2 = y[0] * y[0] + y[1] * y[1]
    rate = (1.0 - p[3]) * p[0] + p[3] * (p[0] * p[0] + p[1] * p[1] - 1.0)
    radial = rate + p[1] * r2 - r2 * r2
    out[0] = radial * y[0] - p[2] * y[1]
    out[1] = p[2] * y[0] + radial * y[1]


@njit(cache=True)
def _bautin_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    r2 = y[0] * y[0] + y[1] * y[1]
    rate = (1.0 - p[3]) * p[0] + p[3] * (p[0] * p[0] + p[1] * p[1] - 1.0)
    radial = rate + p[1] * r2 - r2 * r2
    slope = p[1] - 2.0 * r2  # d radial / d r2
    out[0, 0] = radial + 2.0 * slope * y[0] * y[0]
    out[0, 1] = 2.0 * slope * y[0] * y[1] - p[2]
    out[1, 0] = 2.0 * slope * y[0] * y[1] + p[2]
    out[1, 1] = radial + 2.0 * slope * y[1] * y[1]


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@njit(cache=True)
def _bautin_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 2
    _bautin(y[:n], p, out[:n])
    J = np.empty((n, n))
    _bautin_jacobian(y[:n], p, J)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        out[start : start + n] = J @ y[start : start + n]


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_variational(carray(y, n), carray(p, n_p), carray(out, n))


BAUTIN = System(
    name="bautin",
    state_names=("x", "y"),
    rhs=bautin_rhs,
    jacobian=bautin_jacobian,
    variational=bautin_variational,
)


@njit(cache=True)
def _rings(y, p, out):  # type: ignore[no-untyped-def]
    """r' = -r (r - 1) (r - 2), theta' = 1: rest at the origin (its basin the unit disc), an
    unstable cycle of radius 1 and a stable one of radius 2 (its basin the rest of the plane).
    Odd in y, so R = -I maps solutions to solutions; the stable cycle is its own mirror image."""
    r = math.sqrt(y[0] * y[0] + y[1] * y[1])
    g = -(r - 1.0) * (r - 2.0)
    out[0] = y[0] * g - y[1]
    out[1] = y[1] * g + y[0]


@cfunc(SYSTEM_FUNCTION, cache=True)
def rings_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _rings(carray(y, n), carray(p, n_p), carray(out, n))


RINGS = System(
    name="rings",
    state_names=("x", "y"),
    rhs=rings_rhs,
    symmetry=-np.eye(2),
    importable_as="tests.bogie.systems:RINGS",
)


@njit(cache=True)
def _spiral(y, p, out):  # type: ignore[no-untyped-def]
    """A cycle of radius 1 in (x, y) (period 2 pi) and a transverse pair (u, v) turning a third
    of a revolution a period while it decays at rate p[0]: on the section the returns of a
    start off the cycle turn by 120 degrees and shrink slowly, so they look like a cycle of
    three points, and the only attractor is the cycle (u = v = 0). u pushes x, so that the
    cycle's points on y = 0 carry the turning returns. R = diag(-1, -1, 1, 1)."""
    r2 = y[0] * y[0] + y[1] * y[1]
    out[0] = y[0] * (1.0 - r2) - y[1] + y[2]
    out[1] = y[1] * (1.0 - r2) + y[0]
    out[2] = -p[0] * y[2] - y[3] / 3.0
    out[3] = -p[0] * y[3] + y[2] / 3.0


@cfunc(SYSTEM_FUNCTION, cache=True)
def spiral_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _spiral(carray(y, n), carray(p, n_p), carray(out, n))


SPIRAL = System(
    name="spiral",
    state_names=("x", "y", "u", "v"),
    rhs=spiral_rhs,
    symmetry=np.diag([-1.0, -1.0, 1.0, 1.0]),
    importable_as="tests.bogie.systems:SPIRAL",
)


@njit(cache=True)
def _cusp(y, p, out):  # type: ignore[no-untyped-def]
    """Cycles with a cusp: the radial normal form r' = r g, theta' = 1, g = b1 + b2 u - u^3,
    u = r^2 - 1, p = [b1, b2]. Its cycles are the roots u > -1 of g = 0; for b2 > 0, b1 = u^3 -
    b2 u has a maximum 2 (b2 / 3)^(3/2) at u = -(b2 / 3)^(1/2) and a minimum, its negative, at
    u = +(b2 / 3)^(1/2): two folds of cycles, meeting at the cusp b1 = b2 = 0 (u = 0, r = 1)."""
    u = y[0] * y[0] + y[1] * y[1] - 1.0
    g = p[0] + p[1] * u - u * u * u
    out[0] = g * y[0] - y[1]
    out[1] = y[0] + g * y[1]


@njit(cache=True)
def _cusp_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    u = y[0] * y[0] + y[1] * y[1] - 1.0
    g = p[0] + p[1] * u - u * u * u
    slope = 2.0 * (p[1] - 3.0 * u * u)  # d g / d x = slope x, d g / d y = slope y
    out[0, 0] = g + slope * y[0] * y[0]
    out[0, 1] = slope * y[0] * y[1] - 1.0
    out[1, 0] = slope * y[0] * y[1] + 1.0
    out[1, 1] = g + slope * y[1] * y[1]


@njit(cache=True)
def _cusp_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 2
    _cusp(y[:n], p, out[:n])
    J = np.empty((n, n))
    _cusp_jacobian(y[:n], p, J)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        out[start : start + n] = J @ y[start : start + n]


@cfunc(SYSTEM_FUNCTION, cache=True)
def cusp_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _cusp(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def cusp_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _cusp_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


@cfunc(SYSTEM_FUNCTION, cache=True)
def cusp_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _cusp_variational(carray(y, n), carray(p, n_p), carray(out, n))


CUSP = System(
    name="cusp",
    state_names=("x", "y"),
    rhs=cusp_rhs,
    jacobian=cusp_jacobian,
    variational=cusp_variational,
)


@njit(cache=True)
def _two_pairs(y, p, out):  # type: ignore[no-untyped-def]
    """Two Hopf normal forms and a real mode, uncoupled, p = [mu, q]: pair 1 (x1, y1) of rate
    mu and frequency 1, pair 2 (x2, y2) of rate mu + q - 1.5 and frequency 2.3, each with the
    cubic term -z |z|^2 (first Lyapunov coefficient -2 / frequency), and z' = (mu + q - 0.5) z
    - z^3. Pair 1's Hopf curve is mu = 0; along it the real eigenvalue crosses zero at q = 0.5
    (a zero-Hopf point) and pair 2 crosses the axis at q = 1.5 (a double Hopf point)."""
    mu, q = p[0], p[1]
    r1 = y[0] * y[0] + y[1] * y[1]
    r2 = y[2] * y[2] + y[3] * y[3]
    out[0] = (mu - r1) * y[0] - y[1]
    out[1] = y[0] + (mu - r1) * y[1]
    out[2] = (mu + q - 1.5 - r2) * y[2] - 2.3 * y[3]
    out[3] = 2.3 * y[2] + (mu + q - 1.5 - r2) * y[3]
    out[4] = (mu + q - 0.5) * y[4] - y[4] ** 3


@njit(cache=True)
def _two_pairs_jacobian(y, p, out):  # type: ignore[no-untyped-def]
    mu, q = p[0], p[1]
    out[:, :] = 0.0
    for start, rate, omega in ((0, mu, 1.0), (2, mu + q - 1.5, 2.3)):
        a, b = y[start], y[start + 1]
        r = a * a + b * b
        out[start, start] = rate - r - 2.0 * a * a
        out[start, start + 1] = -2.0 * a * b - omega
        out[start + 1, start] = -2.0 * a * b + omega
        out[start + 1, start + 1] = rate - r - 2.0 * b * b
    out[4, 4] = mu + q - 0.5 - 3.0 * y[4] * y[4]


@cfunc(SYSTEM_FUNCTION, cache=True)
def two_pairs_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _two_pairs(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def two_pairs_jacobian(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _two_pairs_jacobian(carray(y, n), carray(p, n_p), carray(out, (n, n)))


TWO_PAIRS = System(
    name="two_pairs",
    state_names=("x1", "y1", "x2", "y2", "z"),
    rhs=two_pairs_rhs,
    jacobian=two_pairs_jacobian,
)


@njit(cache=True)
def _bautin_stops(y, p, out):  # type: ignore[no-untyped-def]
    """The Bautin normal form (frequency 2) between stops at |x| = eta of stiffness K, p = [b1,
    b2, eta, K] (+ the integrator's piece flag): its cycles of radius r, r^2 = s, solve b1 + b2 s
    - s^2 = 0 while r < eta; the fold of cycles b1 = -b2^2 / 4 (r^2 = b2 / 2) meets the
    grazing curve of the cycles of radius eta, b1 = -b2 eta^2 + eta^4, where the fold's cycle
    reaches the stops: a grazing-fold point at b2 = 2 eta^2, b1 = -eta^4."""
    x, z = y[0], y[1]
    r2 = x * x + z * z
    radial = p[0] + p[1] * r2 - r2 * r2
    eta = p[2]
    touching = p[4] > 0.5 if p.size > 4 else x.real * x.real >= eta * eta
    stop = 0.0 * x
    if touching:
        stop = p[3] * (x - eta) if x.real >= 0.0 else p[3] * (x + eta)
    out[0] = radial * x - 2.0 * z - stop
    out[1] = 2.0 * x + radial * z


@njit(cache=True)
def _bautin_stops_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 2
    _bautin_stops(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _bautin_stops(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_stops_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_stops(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_stops_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_stops_variational(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_stops_switches(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    out[0] = y[0] * y[0] - p[2] * p[2]


BAUTIN_STOPS = System(
    name="bautin_stops",
    state_names=("x", "y"),
    rhs=bautin_stops_rhs,
    switches=bautin_stops_switches,
    n_switches=1,
    symmetry=-np.eye(2),
    variational=bautin_stops_variational,
)


@njit(cache=True)
def _bautin_z(y, p, out):  # type: ignore[no-untyped-def]
    """The Bautin normal form in (x, y) (frequency w) with a transverse z, z' = (r^2 - c) z -
    z^3; p = [b1, b2, w, c]. Odd, so R = -I maps solutions to solutions, and the cycles r^2 = s
    (b1 + b2 s - s^2 = 0, z = 0) are symmetric. On the half-period map z's multiplier is
    -exp(pi (s - c) / w): the symmetry breaks on the cycles s = c, the curve b1 = c^2 - b2 c.
    The fold of cycles b1 = -b2^2 / 4 (s = b2 / 2) breaks the symmetry too where b2 = 2 c: a
    fold-pitchfork (fold-symmetry-breaking) point at (b1, b2) = (-c^2, 2 c), where the two
    curves touch.

    With p[4] = 1 the rate is 4 s (1 - s) - c instead (largest, 1, at s = 1/2): the symmetry
    breaks on two cycles, s = (1 -+ (1 - c)^(1/2)) / 2, which meet at c = 1, where the curve of
    the pitchforks over c turns back."""
    r2 = y[0] * y[0] + y[1] * y[1]
    radial = p[0] + p[1] * r2 - r2 * r2
    bump = p[4] if p.size > 4 else 0.0
    out[0] = radial * y[0] - p[2] * y[1]
    out[1] = p[2] * y[0] + radial * y[1]
    out[2] = ((1.0 - bump) * r2 + bump * 4.0 * r2 * (1.0 - r2) - p[3]) * y[2] - y[2] ** 3


@njit(cache=True)
def _bautin_z_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 3
    _bautin_z(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _bautin_z(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_z_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_z(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_z_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_z_variational(carray(y, n), carray(p, n_p), carray(out, n))


BAUTIN_Z = System(
    name="bautin_z",
    state_names=("x", "y", "z"),
    rhs=bautin_z_rhs,
    symmetry=-np.eye(3),
    variational=bautin_z_variational,
)


@njit(cache=True)
def _bautin_twist(y, p, out):  # type: ignore[no-untyped-def]
    """The Bautin normal form in (x, y) (frequency w) with a transverse plane (u, v) that turns
    by half a revolution a period (a Moebius band): in axes turning at half the cycle's phase
    theta, (xi, eta)' = (s - c, -1) (xi, eta) on the cycle r^2 = s; p = [b1, b2, w, c]. Over a
    period the plane turns by pi, so its multipliers are -exp(2 pi (s - c) / w) and -exp(-2 pi
    / w): one passes -1 on the cycles s = c. On the fold of cycles b1 = -b2^2 / 4 (s = b2 / 2)
    that is at b2 = 2 c: a fold-flip (fold-period-doubling) point at (b1, b2) = (-c^2, 2 c).
    No symmetry (R = -I would turn the axes by pi too)."""
    r2 = y[0] * y[0] + y[1] * y[1]
    radial = p[0] + p[1] * r2 - r2 * r2
    out[0] = radial * y[0] - p[2] * y[1]
    out[1] = p[2] * y[0] + radial * y[1]
    r = np.sqrt(r2) if r2.real > 0 else 1.0 + 0.0 * r2
    cos, sin = y[0] / r, y[1] / r  # (of theta; the rotated rates need no half angle)
    grow, damp = r2 - p[3], -1.0
    mean, half = 0.5 * (grow + damp), 0.5 * (grow - damp)
    u, v = y[2], y[3]
    out[2] = (mean + half * cos) * u + half * sin * v - 0.5 * p[2] * v
    out[3] = half * sin * u + (mean - half * cos) * v + 0.5 * p[2] * u


@njit(cache=True)
def _bautin_twist_variational(y, p, out):  # type: ignore[no-untyped-def]
    n = 4
    _bautin_twist(y[:n], p, out[:n])
    shifted = np.empty(n, dtype=np.complex128)
    value = np.empty(n, dtype=np.complex128)
    for j in range(y.size // n - 1):
        start = n * (j + 1)
        for i in range(n):
            shifted[i] = y[i] + 1e-30j * y[start + i]
        _bautin_twist(shifted, p, value)
        for i in range(n):
            out[start + i] = value[i].imag / 1e-30


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_twist_rhs(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_twist(carray(y, n), carray(p, n_p), carray(out, n))


@cfunc(SYSTEM_FUNCTION, cache=True)
def bautin_twist_variational(n, y, n_p, p, out):  # type: ignore[no-untyped-def]
    _bautin_twist_variational(carray(y, n), carray(p, n_p), carray(out, n))


BAUTIN_TWIST = System(
    name="bautin_twist",
    state_names=("x", "y", "u", "v"),
    rhs=bautin_twist_rhs,
    variational=bautin_twist_variational,
)
