"""Linear discriminant analysis (pure Python: numpy and scipy).

Classes share one within-class covariance ``W``; class ``k`` has mean ``mu_k`` and prior
``pi_k``. The discriminant of a feature vector ``x`` is

    d_k(x) = x^T W^-1 mu_k - 1/2 mu_k^T W^-1 mu_k + ln pi_k

and the posterior ``P(k | x) = softmax_k d_k(x)``. Training computes ``coef = (W^-1 M^T)^T``
and ``intercept`` once, so that a prediction is one matrix-vector product.

The within-class covariance:

* without shrinkage, the pooled maximum-likelihood estimate ``W = sum_k S_k / n``
  (``S_k`` the scatter of class ``k`` about its mean), as scikit-learn's default ``svd``
  solver estimates it;
* with shrinkage, as scikit-learn's ``lsqr``/``eigen`` solvers do: each class's covariance
  is shrunk towards ``mu I`` (``mu`` its mean variance) — with the Ledoit-Wolf optimal
  intensity on the class's standardised features, then scaled back
  (``shrinkage="auto"``, Ledoit & Wolf 2004), or with a fixed intensity in [0, 1] — and
  the classes' estimates are averaged with the priors as weights.

Degenerate training data (a class with fewer than 2 samples, non-finite values, a
singular within-class scatter without shrinkage) raises :class:`DegenerateTrainingData`.
"""
from __future__ import annotations


import numpy as np
from scipy import linalg


class DegenerateTrainingData(ValueError):
    pass


def ledoit_wolf_shrinkage(x: np.ndarray) -> float:
    """Ledoit-Wolf optimal shrinkage intensity of the covariance of samples ``x`` (n, p),
    towards ``mu I`` with ``mu = trace(S)/p`` (Ledoit & Wolf 2004, Lemma 3.2 and 3.3)."""
    x = x - x.mean(axis=0)
    n, p = x.shape
    if p == 1:
        return 0.0
    x2 = x ** 2
    emp_trace = x2.sum(axis=0) / n
    mu = emp_trace.sum() / p
    beta_ = float(np.sum(x2.T @ x2))
    delta_ = float(np.sum((x.T @ x) ** 2)) / n ** 2
    beta = (beta_ / n - delta_) / (p * n)
    delta = (delta_ - 2.0 * mu * emp_trace.sum() + p * mu ** 2) / p
    beta = min(beta, delta)
    return 0.0 if beta == 0 else beta / delta


def _shrunk_class_covariance(x: np.ndarray, shrinkage) -> np.ndarray:
    """Covariance of one class's samples shrunk towards ``mu I``: Ledoit-Wolf on the
    standardised features, scaled back ("auto"), or a fixed intensity on the raw ones."""
    mean = x.mean(axis=0)
    if shrinkage == "auto":
        scale = x.std(axis=0)
        scale[scale == 0] = 1.0
    else:
        scale = np.ones(x.shape[1])
    z = (x - mean) / scale
    emp = z.T @ z / z.shape[0]
    alpha = ledoit_wolf_shrinkage(z) if shrinkage == "auto" else float(shrinkage)
    mu = np.trace(emp) / emp.shape[0]
    shrunk = (1.0 - alpha) * emp
    shrunk.flat[:: emp.shape[0] + 1] += alpha * mu
    return scale[:, None] * shrunk * scale[None, :]


class LDA:
    """Linear discriminant analysis with optional shrinkage and given or empirical priors."""

    def __init__(self, shrinkage=None, priors=None, min_samples_per_class: int = 2):
        if shrinkage is not None and shrinkage != "auto":
            if not (isinstance(shrinkage, (int, float)) and 0.0 <= shrinkage <= 1.0):
                raise ValueError(f"shrinkage {shrinkage!r}: None, 'auto' or a number in [0, 1]")
        self.shrinkage = shrinkage
        self.priors = priors
        self.min_samples_per_class = max(2, int(min_samples_per_class))

    def fit(self, x: np.ndarray, y) -> "LDA":
        x = np.asarray(x, dtype=float)
        y = np.asarray(y)
        if x.ndim != 2 or x.shape[0] != y.shape[0]:
            raise DegenerateTrainingData(f"features {x.shape} and labels {y.shape} do not match")
        if not np.all(np.isfinite(x)):
            raise DegenerateTrainingData("training features contain NaN or infinite values")
        classes, y_idx, counts = np.unique(y, return_inverse=True, return_counts=True)
        if len(classes) < 2:
            raise DegenerateTrainingData(f"need at least 2 classes, got {list(classes)}")
        few = [str(c) for c, n in zip(classes, counts) if n < self.min_samples_per_class]
        if few:
            raise DegenerateTrainingData(
                f"class(es) {few} have fewer than {self.min_samples_per_class} training "
                f"windows; record more of them")
        n, p = x.shape
        k = len(classes)
        if self.priors is None:
            priors = counts / n
        else:
            priors = np.asarray(self.priors, dtype=float)
            if priors.shape != (k,) or np.any(priors <= 0):
                raise ValueError(f"priors must be {k} positive numbers")
            priors = priors / priors.sum()
        means = np.stack([x[y_idx == i].mean(axis=0) for i in range(k)])
        if self.shrinkage is None:
            centred = x - means[y_idx]
            cov = centred.T @ centred / n
            # Singular scatter: a constant feature, collinear features or fewer windows
            # than features. Judged on the correlation matrix, independent of units.
            d = np.sqrt(np.diag(cov))
            if np.any(d == 0):
                bad = [int(i) for i in np.flatnonzero(d == 0)]
                raise DegenerateTrainingData(
                    f"within-class scatter is singular: feature(s) {bad} do not vary within "
                    f"classes; use shrinkage or drop them")
            corr = cov / np.outer(d, d)
            ev = np.linalg.eigvalsh(corr)
            if ev[0] < 1e-10 * ev[-1]:
                raise DegenerateTrainingData(
                    f"within-class scatter is singular (condition "
                    f"{ev[-1] / max(ev[0], 1e-300):.2g},"
                    f" {n} windows for {p} features); use shrinkage or more windows")
        else:
            cov = np.zeros((p, p))
            for i in range(k):
                cov += priors[i] * _shrunk_class_covariance(x[y_idx == i], self.shrinkage)
        return self.set_statistics(classes, means, cov, priors, counts)

    def set_statistics(self, classes, means, covariance, priors, counts) -> "LDA":
        """The discriminants of given class statistics: the classes' means (k, p), the
        within-class covariance (p, p), the priors and the windows each class's statistics
        stand for (kept in the model file, so that it can be adapted without its data)."""
        means = np.asarray(means, dtype=float)
        covariance = np.asarray(covariance, dtype=float)
        priors = np.asarray(priors, dtype=float)
        try:
            coef = linalg.solve(covariance, means.T, assume_a="pos").T
        except (linalg.LinAlgError, ValueError) as exc:
            raise DegenerateTrainingData(f"within-class covariance not invertible: {exc}") from exc
        self.classes_ = np.asarray(classes)
        self.means_ = means
        self.priors_ = priors
        self.covariance_ = covariance
        self.counts_ = np.asarray(counts, dtype=float)
        self.coef_ = coef
        self.intercept_ = -0.5 * np.einsum("kp,kp->k", means, coef) + np.log(priors)
        return self

    def decision_function(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float) @ self.coef_.T + self.intercept_

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        d = self.decision_function(x)
        d = d - d.max(axis=-1, keepdims=True)
        e = np.exp(d)
        return e / e.sum(axis=-1, keepdims=True)

    def predict(self, x: np.ndarray) -> np.ndarray:
        return self.classes_[np.argmax(self.decision_function(x), axis=-1)]

    def predict_one(self, x: np.ndarray) -> tuple[int, float]:
        """Fast path for one feature vector: (class index, posterior of that class)."""
        d = self.coef_ @ x + self.intercept_
        i = int(np.argmax(d))
        e = np.exp(d - d[i])
        return i, float(1.0 / e.sum())

    # -------------------------------------------------------------- serialisation
    def to_dict(self) -> dict:
        return {"classes": [str(c) for c in self.classes_], "coef": self.coef_.tolist(),
                "intercept": self.intercept_.tolist(), "means": self.means_.tolist(),
                "priors": self.priors_.tolist(), "covariance": self.covariance_.tolist(),
                "counts": self.counts_.tolist(), "shrinkage": self.shrinkage}

    @classmethod
    def from_dict(cls, d: dict) -> "LDA":
        m = cls(shrinkage=d.get("shrinkage"))
        m.classes_ = np.array(d["classes"])
        m.coef_ = np.asarray(d["coef"], dtype=float)
        m.intercept_ = np.asarray(d["intercept"], dtype=float)
        m.means_ = np.asarray(d["means"], dtype=float)
        m.priors_ = np.asarray(d["priors"], dtype=float)
        m.covariance_ = np.asarray(d["covariance"], dtype=float)
        m.counts_ = np.asarray(d["counts"], dtype=float)
        k, p = m.coef_.shape
        if (m.intercept_.shape != (k,) or len(m.classes_) != k or m.means_.shape != (k, p)
                or m.covariance_.shape != (p, p) or m.counts_.shape != (k,)):
            raise ValueError("inconsistent LDA arrays")
        if not (np.all(np.isfinite(m.coef_)) and np.all(np.isfinite(m.intercept_))):
            raise ValueError("non-finite LDA coefficients")
        return m
