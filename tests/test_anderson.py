"""Anderson mixing: on a linear map it is a Krylov method, exact after as many steps as the
space has dimensions (with enough history), where plain iteration crawls."""

from __future__ import annotations

import numpy as np

from grammar_evo.geometry.anderson import AndersonMixer


def linear_map(dim: int, radius: float, seed: int):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((dim, dim)))
    a = q @ np.diag(np.linspace(-radius, radius, dim)) @ q.T
    b = rng.standard_normal(dim)
    return a, b, np.linalg.solve(np.eye(dim) - a, b)


def test_linear_fixed_point_in_as_many_steps_as_dimensions():
    a, b, fixed = linear_map(4, 0.95, seed=1)
    mixer = AndersonMixer(5)
    z = np.zeros(4)
    for _ in range(6):
        z = mixer.mix(z, a @ z + b)
    assert np.abs(z - fixed).max() < 1e-9
    # plain iteration is still far off: 0.95⁶ of the start's error remains
    plain = np.zeros(4)
    for _ in range(6):
        plain = a @ plain + b
    assert np.abs(plain - fixed).max() > 1e-2


def test_no_history_is_plain_iteration_and_reset_forgets():
    a, b, _ = linear_map(3, 0.5, seed=2)
    z = np.ones(3)
    assert np.array_equal(AndersonMixer(0).mix(z, a @ z + b), a @ z + b)
    mixer = AndersonMixer(3)
    mixer.mix(z, a @ z + b)
    mixer.reset()
    w = a @ z + b
    # with the history gone, the first mix returns the map value unchanged
    assert np.array_equal(mixer.mix(w, a @ w + b), a @ w + b)


def reference_mix(pairs: list[tuple[np.ndarray, np.ndarray]], depth: int) -> np.ndarray:
    """The type-II Anderson mix of the last ``depth`` differences of the iterates and map
    values ``pairs`` [(z_i, g_i)] by numpy's least squares: ``g_k - ΔG γ`` with ``γ``
    minimising ``|f_k - ΔF γ|``."""
    f = [g - z for z, g in pairs]
    g = [g for _, g in pairs]
    m = min(depth, len(pairs) - 1)
    if m == 0:
        return g[-1]
    k = len(pairs) - 1
    df = np.array([f[i + 1] - f[i] for i in range(k - m, k)])
    dg = np.array([g[i + 1] - g[i] for i in range(k - m, k)])
    gamma = np.linalg.lstsq(df.T, f[-1], rcond=None)[0]
    return g[-1] - gamma @ dg


def test_mixes_follow_the_last_depth_differences_past_a_full_history_and_a_reset():
    # more mixes than the depth holds (the oldest differences dropped in turn), and a reset
    # after which the history starts again from the next pair
    a, b, _ = linear_map(30, 0.98, seed=3)
    depth = 3
    mixer = AndersonMixer(depth)
    z = np.zeros(30)
    since_reset: list[tuple[np.ndarray, np.ndarray]] = []
    for step in range(14):
        if step == 8:
            mixer.reset()
            since_reset = []
        g = a @ z + b
        since_reset.append((z, g))
        mixed = mixer.mix(z, g)
        np.testing.assert_allclose(mixed, reference_mix(since_reset, depth), rtol=1e-9, atol=1e-12)
        z = mixed
