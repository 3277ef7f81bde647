"""Surrogate models that learn from tens of evaluations: ridge regression on quadratic terms and
kernel ridge regression (a Gaussian process's mean) on the bits and counts, their penalties
and length scale chosen by exact leave-one-out error, the better one used per objective.

A least-squares quadratic in g bits has 1 + g + g(g − 1)/2 terms (137 at g = 16) and cannot be
fitted from fewer designs; ridge regression can, and leave-one-out cross-validation picks
the penalty from the data alone — the exact leave-one-out error of every candidate penalty,
in closed form from one singular value decomposition (residual over one minus leverage) — so
no setting is tuned per problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

PENALTIES = tuple(10.0**k for k in np.arange(-6.0, 6.5, 0.5))
"""Candidate ridge penalties, relative to the mean squared singular value of the terms."""


def quadratic_terms(bits: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The columns a quadratic surrogate regresses on, without the constant: every bit, every
    product of two bits, every count and every product of two counts (squares included).

    Parameters
    ----------
    bits : array (k, g) of bool
    counts : array (k, c), already on a common scale

    Returns
    -------
    array (k, g + g(g − 1)/2 + c + c(c + 1)/2)
    """
    b = np.asarray(bits, dtype=float).reshape(len(bits), -1)
    c = np.asarray(counts, dtype=float).reshape(len(b), -1)
    pairs = np.array(list(combinations(range(b.shape[1]), 2)), dtype=np.int64).reshape(-1, 2)
    i, j = np.triu_indices(c.shape[1])
    return np.hstack([b, b[:, pairs[:, 0]] * b[:, pairs[:, 1]], c, c[:, i] * c[:, j]])


def loo_penalty(U: np.ndarray, s: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """The penalty of :data:`PENALTIES` (scaled by the mean of ``s²``) minimising the exact
    leave-one-out mean squared error of ridge regression of centred ``y`` on terms with thin
    SVD ``U diag(s) Vᵀ``, and that error: residuals ``eᵢ / (1 − hᵢᵢ)``, h the hat matrix
    (the centring's own leverage 1/n included)."""
    n = len(y)
    s2 = s**2
    scale = float(np.mean(s2)) if len(s2) else 1.0
    uy = U.T @ y
    best, best_mse = PENALTIES[-1] * scale, np.inf
    for p in PENALTIES:
        lam = p * scale
        w = s2 / (s2 + lam)
        residual = y - U @ (w * uy)
        leverage = (U**2) @ w + 1.0 / n
        if np.any(leverage >= 1.0 - 1e-9):  # a design the fit interpolates: LOO unbounded
            continue
        mse = float(np.mean((residual / (1.0 - leverage)) ** 2))
        if mse < best_mse:
            best, best_mse = lam, mse
    return best, best_mse


@dataclass(frozen=True)
class RidgeFit:
    """A fitted ridge model: term standardisation, coefficients and the chosen penalties."""

    count_mean: np.ndarray
    count_scale: np.ndarray
    term_mean: np.ndarray
    term_scale: np.ndarray
    intercept: np.ndarray
    coef: np.ndarray
    penalties: tuple[float, ...]
    loo_rmse: np.ndarray
    """Leave-one-out root mean squared error per objective at the chosen penalty."""

    def _terms(self, bits, counts) -> np.ndarray:
        c = (np.asarray(counts, dtype=float) - self.count_mean) / self.count_scale
        return (quadratic_terms(bits, c) - self.term_mean) / self.term_scale

    def predict(self, bits: np.ndarray, counts: np.ndarray) -> np.ndarray:
        """Predicted objectives (k, m) of designs given by ``bits`` (k, g), ``counts`` (k, c)."""
        return self.intercept + self._terms(bits, counts) @ self.coef


def _spread(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = x.mean(axis=0)
    std = x.std(axis=0)
    return mean, np.where(std > 0, std, 1.0)


def fit_ridge(bits: np.ndarray, counts: np.ndarray, objectives: np.ndarray) -> RidgeFit:
    """Fit each objective to :func:`quadratic_terms` by ridge regression, the penalty chosen
    by leave-one-out error per objective; return the :class:`RidgeFit`.

    Terms are standardised (so that one penalty treats them alike) and the intercept is not
    penalised.

    Raises
    ------
    ValueError
        If fewer than two designs are given, or the arrays disagree in length.
    """
    bits = np.asarray(bits, dtype=bool)
    counts = np.asarray(counts, dtype=float).reshape(len(bits), -1)
    Y = np.asarray(objectives, dtype=float).reshape(len(bits), -1)
    n = len(bits)
    if n < 2 or len(counts) != n or len(Y) != n:
        raise ValueError(
            f"ridge fit needs at least two designs with matching rows, got bits {bits.shape}, "
            f"counts {counts.shape}, objectives {Y.shape}"
        )
    count_mean, count_scale = _spread(counts)
    T = quadratic_terms(bits, (counts - count_mean) / count_scale)
    term_mean, term_scale = _spread(T)
    T = (T - term_mean) / term_scale
    U, s, Vt = np.linalg.svd(T, full_matrices=False)
    keep = s > s.max(initial=0.0) * 1e-10
    U, s, Vt = U[:, keep], s[keep], Vt[keep]
    intercept = Y.mean(axis=0)
    Yc = Y - intercept
    coef, penalties, errors = np.zeros((T.shape[1], Y.shape[1])), [], []
    for k in range(Y.shape[1]):
        lam, mse = loo_penalty(U, s, Yc[:, k])
        coef[:, k] = Vt.T @ ((s / (s**2 + lam)) * (U.T @ Yc[:, k]))
        penalties.append(lam)
        errors.append(np.sqrt(mse) if np.isfinite(mse) else float(np.std(Yc[:, k])))
    return RidgeFit(
        count_mean,
        count_scale,
        term_mean,
        term_scale,
        intercept,
        coef,
        tuple(penalties),
        np.array(errors),
    )


LENGTH_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)
"""Candidate squared length scales of the kernel, relative to the median squared distance."""
KERNEL_PENALTIES = tuple(10.0**k for k in np.arange(-4.0, 2.5, 0.5))
KERNEL_LIMIT = 400
"""Above this many designs only the ridge model is fitted (the kernel's cost grows as n³)."""


def _inputs(bits, counts, mean, scale) -> np.ndarray:
    c = (np.asarray(counts, dtype=float) - mean) / scale
    return np.hstack([np.asarray(bits, dtype=float).reshape(len(c), -1), c])


def _squared_distances(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    d = (A**2).sum(1)[:, None] + (B**2).sum(1)[None, :] - 2.0 * A @ B.T
    return np.maximum(d, 0.0)


@dataclass(frozen=True)
class KernelFit:
    """A fitted kernel ridge model (a Gaussian kernel on the bits and standardised counts —
    on bits, the squared distance is the number of strip groups two designs differ in)."""

    train: np.ndarray
    count_mean: np.ndarray
    count_scale: np.ndarray
    width: float
    intercept: np.ndarray
    alpha: np.ndarray
    loo_rmse: np.ndarray

    def predict(self, bits: np.ndarray, counts: np.ndarray) -> np.ndarray:
        """Predicted objectives (k, m) of designs given by ``bits`` (k, g), ``counts`` (k, c)."""
        X = _inputs(bits, counts, self.count_mean, self.count_scale)
        return self.intercept + np.exp(-_squared_distances(X, self.train) / self.width) @ self.alpha


def fit_kernel(bits: np.ndarray, counts: np.ndarray, objectives: np.ndarray) -> KernelFit:
    """Fit every objective by kernel ridge regression; the length scale (shared) and the
    penalty (per objective) minimise the exact leave-one-out error; return the
    :class:`KernelFit`.

    Raises
    ------
    ValueError
        If fewer than two designs are given.
    """
    Y = np.asarray(objectives, dtype=float).reshape(len(bits), -1)
    if len(Y) < 2:
        raise ValueError(f"kernel fit needs at least two designs, got {len(Y)}")
    counts = np.asarray(counts, dtype=float).reshape(len(Y), -1)
    mean, scale = _spread(counts)
    X = _inputs(bits, counts, mean, scale)
    d2 = _squared_distances(X, X)
    positive = d2[d2 > 1e-12]
    median = float(np.median(positive)) if len(positive) else 1.0
    intercept = Y.mean(axis=0)
    Yc = Y - intercept
    best = (np.inf, None)
    for ls in LENGTH_SCALES:
        w, V = np.linalg.eigh(np.exp(-d2 / (ls * median)))
        w = np.clip(w, 0.0, None)
        vy, V2 = V.T @ Yc, V**2
        errors = []  # (penalties, objectives) leave-one-out mean squared errors
        for lam in KERNEL_PENALTIES:
            f = w / (w + lam)
            residual = (Yc - V @ (f[:, None] * vy)) / (1.0 - V2 @ f)[:, None]
            errors.append(np.mean(residual**2, axis=0))
        errors = np.array(errors)
        pick = np.argmin(errors, axis=0)
        mses = errors[pick, np.arange(Y.shape[1])].tolist()
        lams = [KERNEL_PENALTIES[i] for i in pick]
        if sum(mses) < best[0]:
            best = (sum(mses), (ls, V, w, vy, lams, mses))
    ls, V, w, vy, lams, mses = best[1]
    alpha = np.column_stack([V @ (vy[:, k] / (w + lam)) for k, lam in enumerate(lams)]).reshape(
        len(Y), -1
    )
    return KernelFit(X, mean, scale, ls * median, intercept, alpha, np.sqrt(np.array(mses)))


@dataclass(frozen=True)
class BestOf:
    """Per objective, the prediction of whichever fitted model had the lower leave-one-out
    error."""

    models: tuple
    choice: np.ndarray
    loo_rmse: np.ndarray

    def predict(self, bits: np.ndarray, counts: np.ndarray) -> np.ndarray:
        """Predicted objectives (k, m)."""
        P = np.stack([m.predict(bits, counts) for m in self.models])
        return P[self.choice, :, np.arange(P.shape[2])].T


def fit_surrogate(bits: np.ndarray, counts: np.ndarray, objectives: np.ndarray) -> BestOf:
    """The ridge model (:func:`fit_ridge`) and, up to :data:`KERNEL_LIMIT` designs, the kernel
    model (:func:`fit_kernel`), each objective predicted by the one of lower leave-one-out
    error; return the :class:`BestOf`.

    Raises
    ------
    ValueError
        If fewer than two designs are given.
    """
    models = [fit_ridge(bits, counts, objectives)]
    if len(bits) <= KERNEL_LIMIT:
        models.append(fit_kernel(bits, counts, objectives))
    errors = np.stack([m.loo_rmse for m in models])
    choice = np.argmin(errors, axis=0)
    return BestOf(tuple(models), choice, errors[choice, np.arange(errors.shape[1])])
