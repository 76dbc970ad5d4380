"""Our LDA against scikit-learn's LinearDiscriminantAnalysis on identical features."""
import numpy as np
import pytest
from sklearn.covariance import ledoit_wolf_shrinkage as sk_lw
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

from emg_classifier.lda import LDA, DegenerateTrainingData, ledoit_wolf_shrinkage


def dataset(seed, n_per=60, k=6, p=12, sep=0.5, n_test=40):
    """Training features (x, y) of k Gaussian classes with a shared covariance, and test
    features drawn from the same classes (``n_test`` each): where the classes overlap,
    so that the posteriors compared are not all saturated at 0 and 1."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((p, p))
    cov = a @ a.T / p + 0.1 * np.eye(p)
    means = rng.standard_normal((k, p)) * sep
    scale = rng.uniform(0.01, 100, p)               # features of very different scales
    counts = rng.integers(n_per // 2, n_per * 2, k)
    x = np.vstack([rng.multivariate_normal(means[i], cov, counts[i]) for i in range(k)])
    y = np.repeat([f"c{i}" for i in range(k)], counts)
    xt = np.vstack([rng.multivariate_normal(means[i], cov, n_test) for i in range(k)])
    return x * scale, y, xt * scale


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("ours_kw,sk_kw", [
    ({}, {}),                                                     # svd solver, no shrinkage
    ({"shrinkage": "auto"}, {"solver": "lsqr", "shrinkage": "auto"}),
    ({"shrinkage": 0.3}, {"solver": "lsqr", "shrinkage": 0.3}),
])
def test_agrees_with_sklearn(seed, ours_kw, sk_kw):
    x, y, xt = dataset(seed)
    ours = LDA(**ours_kw).fit(x, y)
    ref = LinearDiscriminantAnalysis(**sk_kw).fit(x, y)
    assert list(ours.classes_) == list(ref.classes_)
    # The test points are where the classifier is uncertain too, not only where it is sure.
    top = ref.predict_proba(xt).max(axis=1)
    assert np.mean(top < 0.99) > 0.5 and np.mean(top < 0.9) > 0.3, np.percentile(top, [5, 50])
    same = np.mean(ours.predict(xt) == ref.predict(xt))
    assert same >= 0.999
    assert np.max(np.abs(ours.predict_proba(xt) - ref.predict_proba(xt))) < 1e-6
    # The single-window fast path agrees with the batch path.
    for row in xt[:20]:
        i, post = ours.predict_one(row)
        assert ours.classes_[i] == ours.predict(row[None])[0]
        assert post == pytest.approx(ours.predict_proba(row[None])[0, i], rel=1e-12)


def test_priors_as_given():
    x, y, _ = dataset(7)
    pri = np.linspace(1, 2, 6)
    pri /= pri.sum()
    ours = LDA(priors=pri).fit(x, y)
    ref = LinearDiscriminantAnalysis(priors=pri).fit(x, y)
    assert np.max(np.abs(ours.predict_proba(x) - ref.predict_proba(x))) < 1e-6


def test_ledoit_wolf_intensity_matches_sklearn():
    rng = np.random.default_rng(3)
    for n, p in [(20, 5), (50, 40), (200, 10)]:
        x = rng.standard_normal((n, p)) @ rng.standard_normal((p, p))
        reference = sk_lw(x - x.mean(0), assume_centered=True)
        assert ledoit_wolf_shrinkage(x) == pytest.approx(reference, rel=1e-10)


def test_degenerate_training_data_is_a_clear_error():
    x, y, _ = dataset(1)
    with pytest.raises(DegenerateTrainingData, match=r"class\(es\) \['c9'\] have fewer than 2"):
        LDA().fit(np.vstack([x, x[:1]]), np.r_[y, ["c9"]])
    xc = x.copy()
    xc[:, 3] = 1.0
    with pytest.raises(DegenerateTrainingData, match=r"feature\(s\) \[3\] do not vary"):
        LDA().fit(xc, y)
    xl = np.c_[x, x[:, 0] * 2.0]                 # a collinear feature
    with pytest.raises(DegenerateTrainingData, match="singular"):
        LDA().fit(xl, y)
    LDA(shrinkage="auto").fit(xl, y)              # shrinkage makes it well posed
    xn = x.copy()
    xn[0, 0] = np.nan
    with pytest.raises(DegenerateTrainingData, match="NaN"):
        LDA().fit(xn, y)
    with pytest.raises(DegenerateTrainingData, match="at least 2 classes"):
        LDA().fit(x, np.full(len(y), "a"))
