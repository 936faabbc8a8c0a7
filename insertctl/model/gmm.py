"""Gaussian mixture over (wrench φ, angular velocity ω) and its conditional p(ω | φ), as in the
collaborative paper (Sec. III-B): a GMM fitted by EM, K chosen by BIC, then per control step
either the conditional's expectation (GMR) or a sample from it.

For component k with blocks μ = (μ_φ, μ_ω) and Σ = [[Σ_φφ, Σ_φω], [Σ_ωφ, Σ_ωω]]:

    p_k(ω | φ) = N(ω; μ_ω + Σ_ωφ Σ_φφ⁻¹ (φ − μ_φ),  Σ_ωω − Σ_ωφ Σ_φφ⁻¹ Σ_φω)      eq. (2)
    h_k(φ) = π_k N(φ; μ_φ, Σ_φφ) / Σ_j π_j N(φ; μ_φj, Σ_φφj)                    eq. (3)
    p(ω | φ) = Σ_k h_k(φ) p_k(ω | φ)                                            eq. (4)

GMR is E{p(ω | φ)} = Σ_k h_k(φ) m_k(φ). Everything that does not depend on φ is computed once
(`ConditionalGMM.__init__`): per component the whitening L_k⁻¹ of Σ_φφ (Cholesky), the
regression A_k = Σ_ωφ Σ_φφ⁻¹ and offset b_k = μ_ω − A_k μ_φ, the conditional covariance's
Cholesky factor, and log π_k − ½ log det Σ_φφ. A query is then two fused matrix products over
all components at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BicSweep:
    ks: list[int]
    bic: list[float]
    best_k: int


def fit_gmm_bic(data: np.ndarray, k_max: int = 20, seed: int = 0, n_init: int = 1):
    """GaussianMixture (full covariances) for K = 1…k_max on the rows of `data`; the one of
    lowest BIC, and the sweep (for the BIC figure)."""
    from sklearn.mixture import GaussianMixture

    k_max = max(1, min(k_max, len(data) - 1))
    fits, bics = [], []
    for k in range(1, k_max + 1):
        gmm = GaussianMixture(
            n_components=k, covariance_type="full", random_state=seed, n_init=n_init,
            reg_covar=1e-6,
        )  # fmt: skip
        gmm.fit(data)
        fits.append(gmm)
        bics.append(float(gmm.bic(data)))
    best = int(np.argmin(bics))
    return fits[best], BicSweep(list(range(1, k_max + 1)), bics, best + 1)


class ConditionalGMM:
    """p(ω | φ) of a joint GMM over (φ, ω): `in_dims` first, then the rest."""

    def __init__(self, weights: np.ndarray, means: np.ndarray, covs: np.ndarray, in_dims: int):
        weights, means, covs = (np.asarray(a, dtype=float) for a in (weights, means, covs))
        k, d = means.shape
        p = in_dims
        q = d - p
        self.k, self.p, self.q = k, p, q
        whiten = np.empty((k, p, p))
        regress = np.empty((k, q, p))
        offset = np.empty((k, q))
        chol_cond = np.empty((k, q, q))
        log_norm = np.empty(k)
        for j in range(k):
            s_ff, s_fw = covs[j, :p, :p], covs[j, :p, p:]
            s_ww = covs[j, p:, p:]
            chol = np.linalg.cholesky(s_ff)
            whiten[j] = np.linalg.inv(chol)
            regress[j] = np.linalg.solve(s_ff, s_fw).T  # Σ_ωφ Σ_φφ⁻¹ (Σ_φφ symmetric)
            offset[j] = means[j, p:] - regress[j] @ means[j, :p]
            cond = s_ww - regress[j] @ s_fw
            chol_cond[j] = np.linalg.cholesky(0.5 * (cond + cond.T))
            log_norm[j] = np.log(weights[j]) - np.log(np.diag(chol)).sum()
        # fused: one product whitens φ for every component, one gives every component's mean
        self._whiten = whiten.reshape(k * p, p)
        self._whitened_means = np.einsum("kij,kj->ki", whiten, means[:, :p]).reshape(k * p)
        self._regress = regress.reshape(k * q, p)
        self._offset = offset.reshape(k * q)
        self._log_norm = log_norm
        self.chol_cond = chol_cond
        self.regress, self.offset = regress, offset

    @classmethod
    def from_sklearn(cls, gmm, in_dims: int) -> ConditionalGMM:
        return cls(gmm.weights_, gmm.means_, gmm.covariances_, in_dims)

    def responsibilities(self, phi: np.ndarray) -> np.ndarray:
        """h_k(φ), eq. (3)."""
        z = (self._whiten @ phi - self._whitened_means).reshape(self.k, self.p)
        log_h = self._log_norm - 0.5 * np.einsum("ki,ki->k", z, z)
        log_h -= log_h.max()
        h = np.exp(log_h)
        return h / h.sum()

    def component_means(self, phi: np.ndarray) -> np.ndarray:
        """m_k(φ) = μ_ω + Σ_ωφ Σ_φφ⁻¹ (φ − μ_φ) for every k, eq. (2); shape (K, q)."""
        return (self._regress @ phi + self._offset).reshape(self.k, self.q)

    def gmr(self, phi: np.ndarray) -> np.ndarray:
        """E{p(ω | φ)}: scheme E."""
        return self.responsibilities(phi) @ self.component_means(phi)

    def gmr_many(self, phis: np.ndarray) -> np.ndarray:
        """`gmr` for each row of `phis` (n, p) at once: (n, q)."""
        phis = np.atleast_2d(np.asarray(phis, dtype=float))
        n = len(phis)
        z = (phis @ self._whiten.T - self._whitened_means).reshape(n, self.k, self.p)
        log_h = self._log_norm - 0.5 * np.einsum("nki,nki->nk", z, z)
        h = np.exp(log_h - log_h.max(axis=1, keepdims=True))
        h /= h.sum(axis=1, keepdims=True)
        means = (phis @ self._regress.T + self._offset).reshape(n, self.k, self.q)
        return np.einsum("nk,nkq->nq", h, means)

    def sample(self, phi: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """ω ~ p(ω | φ), eq. (4): a component by h_k(φ), then its Gaussian. Scheme D."""
        h = self.responsibilities(phi)
        j = min(
            int(np.searchsorted(np.cumsum(h), rng.random() * h.sum(), side="right")), self.k - 1
        )
        m = self.regress[j] @ phi + self.offset[j]
        return m + self.chol_cond[j] @ rng.standard_normal(self.q)


PHI = ["f_x_n", "f_y_n", "f_z_n", "t_x_nm", "t_y_nm", "t_z_nm"]
OMEGA = ["w_x_rad_s", "w_y_rad_s", "w_z_rad_s"]


def fit_gmm(samples, params) -> dict:
    """The train stage's `gmm` model: a GMM over (φ, ω) of the collected demonstrations (the
    collaborative kind's samples), K by BIC; with the ω statistics schemes B and C draw on.
    Plain JSON: weights, means, covariances, the BIC sweep."""

    rows = samples
    if params.objects:
        rows = rows[rows["object_name"].isin(params.objects)]
    missing = sorted(set(params.objects) - set(samples["object_name"]))
    if missing:
        raise ValueError(
            f"train.models: gmm: no demonstrations of {', '.join(missing)} were collected"
        )
    rows, attempts = _demonstrations(rows, params)
    data = rows[PHI + OMEGA].to_numpy(dtype=float)
    if len(data) < 10:
        what = "completed demonstrations'" if params.completed_only else "demonstration"
        raise ValueError(
            f"train.models: gmm: {len(data)} {what} samples of {attempts} attempts; collect more (the hole found and the teacher completing the insertion)"
        )
    gmm, sweep = fit_gmm_bic(data, params.k_max, params.seed, params.n_init)
    decimated = {}
    if params.decimate > 1:
        every = rows.groupby("episode_id", sort=False).cumcount() % params.decimate == 0
        thin = rows[every.to_numpy()][PHI + OMEGA].to_numpy(dtype=float)
        if len(thin) >= 10:
            _, low = fit_gmm_bic(thin, params.k_max, params.seed, params.n_init)
            decimated = {
                "bic_decimated": {"every": params.decimate, "k": low.ks, "bic": low.bic},
                "k_decimated": low.best_k,
            }
    return {
        "k": sweep.best_k,
        "weights": gmm.weights_.tolist(),
        "means": gmm.means_.tolist(),
        "covariances": gmm.covariances_.tolist(),
        "bic": {"k": sweep.ks, "bic": sweep.bic},
        "n_samples": len(data),
        "n_demonstrations": int(rows["episode_id"].nunique()),
        "n_attempts": attempts,  # up to the last one used; the failed ones left out
        "episodes": sorted(int(e) for e in rows["episode_id"].unique()),  # those fitted on
        "objects": sorted(set(rows["object_name"])),
        **decimated,
        **omega_stats(data[:, 6:]),
    }


def _demonstrations(rows, params):
    """The demonstrations the GMM is fitted on, and how many attempts they took: per object
    the completed ones (or all, `completed_only` false), the first `demonstrations` of them in
    the collect's order where set, each failed attempt replaced by the next."""
    completed = params.completed_only and "episode_success" in rows
    if params.demonstrations is None:
        attempts = int(rows["episode_id"].nunique())
        return (rows[rows["episode_success"].astype(bool)] if completed else rows), attempts
    keep, attempts = [], 0
    for name, of in rows.groupby("object_name", sort=True):
        episodes = (
            of.groupby("episode_id", sort=True)["episode_success"].first() if completed else None
        )
        ids = sorted(of["episode_id"].unique())
        good = [e for e in ids if episodes is None or bool(episodes[e])]
        if len(good) < params.demonstrations:
            raise ValueError(
                f"train.models: gmm: params.demonstrations: {len(good)} of the {len(ids)} attempts on {name} completed, {params.demonstrations} asked; collect more attempts (collect.episodes_per_object)"
            )
        chosen = good[: params.demonstrations]
        keep += chosen
        attempts += sum(1 for e in ids if e <= chosen[-1])
    return rows[rows["episode_id"].isin(keep)], attempts


def omega_stats(omega: np.ndarray) -> dict:
    """Σ_ω (B) and the min and max of the centred ω per component (C)."""
    omega = np.asarray(omega, dtype=float)
    centred = omega - omega.mean(axis=0)
    return {
        "omega_cov": np.cov(omega.T).tolist(),
        "omega_low": centred.min(axis=0).tolist(),
        "omega_high": centred.max(axis=0).tolist(),
    }
