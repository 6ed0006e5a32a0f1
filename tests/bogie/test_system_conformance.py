"""One conformance test every system runs: shapes, Jacobian, symmetry, switching functions."""

from __future__ import annotations

import numpy as np
import pytest

from bogie.dynamics import System, integrate
from bogie.model import BOGIE, presets
from tests.bogie.systems import LORENZ, OSCILLATOR, STOP, linear_system

rng = np.random.default_rng(11)
CASES = [
    (BOGIE, presets.get("reference").to_vector(100.0), 0.005),
    (OSCILLATOR, np.array([2.0]), 1.0),
    (LORENZ, np.array([10.0, 28.0, 8 / 3]), 5.0),
    (STOP, np.array([400.0]), 0.5),
    (linear_system(4), rng.normal(size=16), 1.0),
]


@pytest.mark.parametrize(("system", "p", "scale"), CASES, ids=lambda c: getattr(c, "name", ""))
def test_system_conformance(system: System, p: np.ndarray, scale: float) -> None:
    n = system.dimension
    assert len(set(system.state_names)) == n
    for y in np.random.default_rng(3).normal(size=(5, n)) * scale:
        f = system.evaluate(y, p)
        assert f.shape == (n,) and np.all(np.isfinite(f))
        if system.jacobian is not None:
            J = system.evaluate_jacobian(y, p)
            step = 1e-6 * scale
            fd = np.array(
                [
                    (system.evaluate(y + step * e, p) - system.evaluate(y - step * e, p))
                    / (2 * step)
                    for e in np.eye(n)
                ]
            ).T
            assert np.allclose(J, fd, rtol=1e-5, atol=1e-6 * max(1.0, np.abs(J).max()))
        if system.symmetry is not None:
            R = system.symmetry
            assert np.allclose(
                system.evaluate(R @ y, p), R @ f, rtol=1e-12, atol=1e-12 * np.abs(f).max()
            )
        if system.variational is not None and system.jacobian is not None:
            k = 2
            V = np.random.default_rng(5).normal(size=(k, n))
            tangent = system.tangent_system(k)
            out = tangent.evaluate(np.concatenate([y, V.ravel()]), p)
            J = system.evaluate_jacobian(y, p)
            assert np.allclose(out[:n], f, rtol=1e-14, atol=0)
            assert np.allclose(
                out[n:].reshape(k, n), V @ J.T, rtol=1e-9, atol=1e-9 * np.abs(J).max()
            )
        if system.switches is not None:
            assert system.evaluate_switches(y, p).shape == (system.n_switches,)
    result = integrate(system, p, np.full(n, 0.1 * scale), 0.1)
    assert result.success
