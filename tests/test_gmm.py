"""GMM conditioning (collaborative paper eqs. (2)–(4)) against brute force, BIC's choice of K,
and the sampler's moments."""

from __future__ import annotations

import numpy as np
import pytest

from insertctl.model.gmm import ConditionalGMM, fit_gmm_bic

# a 2-D toy: φ and ω one dimension each, three correlated components
WEIGHTS = np.array([0.5, 0.3, 0.2])
MEANS = np.array([[0.0, 1.0], [2.0, -1.0], [-1.5, 0.5]])
COVS = np.array(
    [
        [[1.0, 0.6], [0.6, 0.8]],
        [[0.5, -0.3], [-0.3, 0.4]],
        [[0.7, 0.1], [0.1, 0.3]],
    ]
)


def joint_density(phi: float, omega: np.ndarray) -> np.ndarray:
    """p(φ, ω) straight from the mixture, on a grid of ω."""
    total = np.zeros_like(omega)
    for w, m, c in zip(WEIGHTS, MEANS, COVS, strict=True):
        inv, det = np.linalg.inv(c), np.linalg.det(c)
        d = np.stack([np.full_like(omega, phi) - m[0], omega - m[1]])
        total += (
            w
            * np.exp(-0.5 * np.einsum("i...,ij,j...->...", d, inv, d))
            / (2 * np.pi * np.sqrt(det))
        )
    return total


@pytest.mark.parametrize("phi", [-2.0, -0.3, 0.0, 1.1, 2.5])
def test_gmr_and_conditional_variance_match_a_numerical_conditional(phi):
    cond = ConditionalGMM(WEIGHTS, MEANS, COVS, in_dims=1)
    grid = np.linspace(-8, 8, 40001)
    dens = joint_density(phi, grid)
    dens /= np.trapezoid(dens, grid)
    mean = np.trapezoid(grid * dens, grid)
    var = np.trapezoid((grid - mean) ** 2 * dens, grid)
    assert cond.gmr(np.array([phi]))[0] == pytest.approx(mean, abs=1e-6)
    # law of total variance from the closed form
    h = cond.responsibilities(np.array([phi]))
    m = cond.component_means(np.array([phi]))[:, 0]
    s2 = cond.chol_cond[:, 0, 0] ** 2
    assert h @ (s2 + m**2) - (h @ m) ** 2 == pytest.approx(var, rel=1e-5)


def test_the_samplers_moments_match_the_conditional():
    cond = ConditionalGMM(WEIGHTS, MEANS, COVS, in_dims=1)
    phi = np.array([0.7])
    rng = np.random.default_rng(3)
    draws = np.array([cond.sample(phi, rng)[0] for _ in range(40000)])
    h, m = cond.responsibilities(phi), cond.component_means(phi)[:, 0]
    s2 = cond.chol_cond[:, 0, 0] ** 2
    mean, var = h @ m, h @ (s2 + m**2) - (h @ m) ** 2
    assert draws.mean() == pytest.approx(mean, abs=4 * np.sqrt(var / len(draws)))
    assert draws.var() == pytest.approx(var, rel=0.03)


def test_conditioning_a_six_to_three_dimensional_mixture_matches_one_gaussian_at_a_time():
    rng = np.random.default_rng(0)
    k, d = 4, 9
    a = rng.normal(size=(k, d, d))
    covs = a @ a.transpose(0, 2, 1) + d * np.eye(d)
    means = rng.normal(size=(k, d))
    weights = rng.dirichlet(np.ones(k))
    cond = ConditionalGMM(weights, means, covs, in_dims=6)
    phi = rng.normal(size=6)
    logs, ms = [], []
    for j in range(k):
        s_ff, s_wf = covs[j, :6, :6], covs[j, 6:, :6]
        diff = phi - means[j, :6]
        logs.append(
            np.log(weights[j])
            - 0.5 * diff @ np.linalg.solve(s_ff, diff)
            - 0.5 * np.log(np.linalg.det(s_ff))
        )
        ms.append(means[j, 6:] + s_wf @ np.linalg.solve(s_ff, diff))
    h = np.exp(np.array(logs) - max(logs))
    h /= h.sum()
    np.testing.assert_allclose(cond.responsibilities(phi), h, rtol=1e-9)
    np.testing.assert_allclose(cond.gmr(phi), h @ np.array(ms), rtol=1e-9)
    # many states at once give each one's regression (far ones too: no overflow)
    phis = np.vstack([phi, rng.normal(size=(5, 6)) * [1, 1, 1, 30, 30, 30]])
    np.testing.assert_allclose(cond.gmr_many(phis), [cond.gmr(f) for f in phis], rtol=1e-9, atol=1e-12)  # fmt: skip


def test_bic_picks_the_true_number_of_components():
    rng = np.random.default_rng(1)
    centres = np.array([[0, 0, 0], [6, 0, 1], [0, 6, -1]], dtype=float)
    data = np.concatenate([rng.normal(c, 0.5, size=(300, 3)) for c in centres])
    gmm, sweep = fit_gmm_bic(data, k_max=6, seed=0)
    assert sweep.best_k == 3 == gmm.n_components
    assert sweep.ks == [1, 2, 3, 4, 5, 6] and min(sweep.bic) == sweep.bic[2]
