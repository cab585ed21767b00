"""Fast-IGMN: the fast incremental Gaussian mixture network (Pinto & Engel 2015), regression.

The mixture models the joint vector z = [x; y] (D = D_in + 1). Each component keeps its
mean, precision matrix Lambda = C^-1, log|C|, accumulated posterior ``sp`` and age ``v``.

Learning one sample (``partial_fit`` streams sample by sample):

1. Mahalanobis distances d2_j = (z - mu_j)^T Lambda_j (z - mu_j).
2. Novelty: with no component, or d2_j >= chi2.ppf(1 - beta, D) for every j, create one
   at z with diagonal covariance (delta * std(z))^2 — std from a running estimate of the
   stream — sp = 1, v = 1. Then update every component, the new one included
   ("create, then update").
3. Posteriors p(j|z) in the log domain; v_j += 1; sp_j += p(j|z); w_j = p(j|z) / sp_j;
   e = z - mu_j; mu_j += w_j e, and the covariance by the *exact single rank-one update*
   C' = (1 - w)(C + w e e^T), applied to the precision with Sherman-Morrison:
   Lambda' = [Lambda - w (Lambda e)(Lambda e)^T / (1 + w e^T Lambda e)] / (1 - w),
   log|C'| = log|C| + D log(1 - w) + log(1 + w e^T Lambda e).
   It is always positive definite; the paper's two-step form (rank-one update then
   downdate) goes NaN on real streams (``shared/reference/fast-igmn.md``, "the trap").
   Because sp >= 1 before the update, w <= 1/2 and 1 - w never vanishes.
4. Prune components with v_j > v_min and sp_j < sp_min (the strongest one always stays).

Recall (``predict``) is Gaussian-mixture regression with the Schur complement:
y_j = mu_y - Lambda_yy^-1 Lambda_yx (x - mu_x); the input marginal has precision
P_j = Lambda_xx - Lambda_xy Lambda_yy^-1 Lambda_yx and log|C_xx| = log|C| + log|Lambda_yy|;
the weights are p(j) N(x; mu_x, P_j^-1), normalised in the log domain. With
``return_std=True`` the predictive standard deviation of the mixture is returned: each
component contributes its conditional variance Lambda_yy^-1, inflated as a linear fit's
prediction interval with sp_j effective samples, (1 + (1 + m_j) / sp_j) with m_j the
input Mahalanobis distance, so the uncertainty grows away from the data.

Mahalanobis distances and the updates are affine-equivariant, so the model lives in the
raw coordinates; only the initial widths use the running standard deviation (Welford).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import chi2
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from models._validation import validated

_LOG_2PI = np.log(2.0 * np.pi)


def _logsumexp(a: np.ndarray, axis: int = -1) -> np.ndarray:
    """log(sum(exp(a))) along ``axis``, keeping it (numpy only: scipy's costs ~0.1 ms)."""
    top = a.max(axis=axis, keepdims=True)
    return top + np.log(np.exp(a - top).sum(axis=axis, keepdims=True))
_STD_FLOOR = 1e-3  # relative to 1 + |mean|: width of a new component along a constant dimension


class FastIGMNRegressor(RegressorMixin, BaseEstimator):
    """Fast incremental Gaussian mixture network for regression.

    Parameters
    ----------
    delta : width of a new component, in standard deviations of the data seen so far.
    beta : novelty level; a sample outside every component's 1 - beta chi-square region
        creates a component.
    v_min : age (samples seen) after which a weak component may be pruned.
    sp_min : accumulated posterior below which an old component is pruned.
    forgetting : local forgetting rate in [0, 1): before each sample, every component's
        accumulated posterior shrinks by this fraction of its responsibility for the
        sample's input (never below 1), so a mixture tracks a CoT that drifts where the
        robot walks again; 0 (the default) remembers everything, as the thesis' IGMN.

    Attributes
    ----------
    means_ : (K, D) component means over [x, y].
    precisions_ : (K, D, D) component precision matrices.
    log_dets_ : (K,) log-determinants of the covariances.
    sp_ : (K,) accumulated posteriors.  v_ : (K,) ages.
    n_components_ : K.  n_features_in_ : D_in.  n_samples_seen_ : samples learned.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> model = FastIGMNRegressor().partial_fit(X, 3.0 * X.ravel() + 1.0)
    >>> round(float(model.predict([[0.5]])[0]), 3), model.n_components_
    (2.499, 1)
    """

    def __init__(
        self, delta: float = 1.0, beta: float = 0.1, v_min: int = 5, sp_min: float = 3.0, forgetting: float = 0.0
    ) -> None:
        self.delta = delta
        self.beta = beta
        self.v_min = v_min
        self.sp_min = sp_min
        self.forgetting = forgetting

    # ------------------------------------------------------------------ learning

    def fit(self, X, y) -> FastIGMNRegressor:
        """Forget everything, then learn the samples in order."""
        for attr in [a for a in vars(self) if a.endswith("_") and not a.startswith("__")]:
            delattr(self, attr)
        return self.partial_fit(X, y)

    def partial_fit(self, X, y) -> FastIGMNRegressor:
        """Learn the samples of (X, y) one by one, in order."""
        first = not hasattr(self, "means_")
        X, y = validated(self, X, y, reset=first)
        Z = np.column_stack([X, y])
        if first:
            self._init_state(Z.shape[1])
        self._update_moments(Z)
        scale = np.maximum(np.sqrt(self.z_var_), _STD_FLOOR * (1.0 + np.abs(self.z_mean_)))
        sigma2 = (self.delta * scale) ** 2
        for z in Z:
            self._learn_one(z, sigma2)
        return self

    def _init_state(self, d: int) -> None:
        self.means_ = np.empty((0, d))
        self.precisions_ = np.empty((0, d, d))
        self.log_dets_ = np.empty(0)
        self.sp_ = np.empty(0)
        self.v_ = np.empty(0)
        self.n_samples_seen_ = 0
        self.z_mean_ = np.zeros(d)
        self.z_var_ = np.zeros(d)
        self.chi2_threshold_ = float(chi2.ppf(1.0 - self.beta, d))

    def _update_moments(self, Z: np.ndarray) -> None:
        """Chan/Welford merge of the batch's mean and variance into the running ones."""
        n_a, n_b = self.n_samples_seen_, len(Z)
        mean_b, var_b = Z.mean(axis=0), Z.var(axis=0)
        n = n_a + n_b
        delta = mean_b - self.z_mean_
        m2 = self.z_var_ * n_a + var_b * n_b + delta**2 * n_a * n_b / n
        self.z_mean_ = self.z_mean_ + delta * n_b / n
        self.z_var_ = m2 / n

    def _learn_one(self, z: np.ndarray, sigma2: np.ndarray) -> None:
        d = z.size
        e = z - self.means_
        lam_e = np.einsum("kij,kj->ki", self.precisions_, e)
        d2 = np.einsum("ki,ki->k", e, lam_e)
        if d2.size == 0 or np.all(d2 >= self.chi2_threshold_):
            self._create(z, sigma2)
            e = np.vstack([e, np.zeros(d)])
            lam_e = np.vstack([lam_e, np.zeros(d)])
            d2 = np.append(d2, 0.0)
        log_like = -0.5 * (d2 + self.log_dets_ + d * _LOG_2PI)
        log_joint = log_like + np.log(self.sp_)
        post = np.exp(log_joint - _logsumexp(log_joint))
        self.v_ += 1.0
        if self.forgetting > 0.0:  # local forgetting: only where this input falls
            forgotten = self.sp_ * (1.0 - self.forgetting * self._input_responsibility(z[:-1]))
            self.sp_ = np.maximum(forgotten, 1.0)  # sp >= 1 keeps w <= 1/2
        self.sp_ += post
        w = post / self.sp_
        self.means_ += w[:, None] * e
        # exact rank-one update of the weighted covariance, on the precision
        # (v v^T with v = sqrt(w/q) Lambda e is bitwise symmetric; c u u^T is not, and the
        # 1/(1 - w) factor would grow that asymmetry until Lambda stops being PD)
        q = 1.0 + w * d2
        v = np.sqrt(w / q)[:, None] * lam_e
        self.precisions_ = (self.precisions_ - v[:, :, None] * v[:, None, :]) / (1.0 - w)[:, None, None]
        self.log_dets_ += d * np.log1p(-w) + np.log(q)
        self.n_samples_seen_ += 1
        self._prune()

    def _create(self, z: np.ndarray, sigma2: np.ndarray) -> None:
        self.means_ = np.vstack([self.means_, z])
        self.precisions_ = np.concatenate([self.precisions_, np.diag(1.0 / sigma2)[None]])
        self.log_dets_ = np.append(self.log_dets_, np.log(sigma2).sum())
        self.sp_ = np.append(self.sp_, 1.0)
        self.v_ = np.append(self.v_, 1.0)

    def _prune(self) -> None:
        weak = (self.v_ > self.v_min) & (self.sp_ < self.sp_min)
        if not weak.any():
            return
        weak[np.argmax(self.sp_)] = False
        keep = ~weak
        self.means_, self.precisions_ = self.means_[keep], self.precisions_[keep]
        self.log_dets_, self.sp_, self.v_ = self.log_dets_[keep], self.sp_[keep], self.v_[keep]

    # ------------------------------------------------------------------ recall

    @property
    def n_components_(self) -> int:
        check_is_fitted(self)
        return len(self.sp_)

    def _conditionals(self, X: np.ndarray):
        """Per-component recall terms for inputs X (n, D_in): log weights (n, K),
        conditional means (n, K), input Mahalanobis distances (n, K), Lambda_yy (K,)."""
        n_in = X.shape[1]
        mu_x, mu_y = self.means_[:, :n_in], self.means_[:, n_in]
        lam_xx = self.precisions_[:, :n_in, :n_in]
        lam_xy = self.precisions_[:, :n_in, n_in]  # (K, D_in)
        lam_yy = self.precisions_[:, n_in, n_in]  # (K,)
        schur = lam_xx - lam_xy[:, :, None] * lam_xy[:, None, :] / lam_yy[:, None, None]
        log_det_xx = self.log_dets_ + np.log(lam_yy)
        e = X[:, None, :] - mu_x[None]  # (n, K, D_in)
        m = np.einsum("nki,kij,nkj->nk", e, schur, e)
        y_k = mu_y[None] - np.einsum("ki,nki->nk", lam_xy, e) / lam_yy[None]
        log_w = np.log(self.sp_)[None] - 0.5 * (m + log_det_xx[None])
        return log_w - _logsumexp(log_w, axis=1), y_k, m, lam_yy

    def _input_responsibility(self, x: np.ndarray) -> np.ndarray:
        """p(j | x) of one input (D_in,), as recall weighs the components, (K,)."""
        return np.exp(self._conditionals(x[None])[0][0])

    def predict(self, X, return_std: bool = False):
        """Conditional mean of y given X (n,), and its standard deviation if asked."""
        check_is_fitted(self)
        X = validated(self, X, reset=False)
        log_w, y_k, m, lam_yy = self._conditionals(X)
        w = np.exp(log_w)
        mean = np.einsum("nk,nk->n", w, y_k)
        if not return_std:
            return mean
        var_k = (1.0 + (1.0 + m) / self.sp_[None]) / lam_yy[None]
        var = np.einsum("nk,nk->n", w, var_k + y_k**2) - mean**2
        return mean, np.sqrt(np.maximum(var, 0.0))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # 200 samples in 11 dimensions (scikit-learn's check_regressors_train) split into
        # several thin components at delta = 1: R^2 about 0.3 there, not the 0.5 asked
        tags.regressor_tags.poor_score = True
        return tags
