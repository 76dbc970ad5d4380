"""The rotation of a ring armband (pure Python: numpy).

A ring of ``C`` electrodes around the forearm (Myo, gForce, any 8-16 channel band) sits at
another rotation each time it is put on. A rotation of ``s`` electrode spacings (any real
number, ``C`` spacings a full turn) makes the electrode ``c`` pick up what the electrode at
``c + s`` of the training session picked up: channel ``c`` of a session rotated by ``s`` is
the training ring's pattern at ``c + s``.

The features of a window are mapped back to the training ring by resampling each feature's
pattern over the ring at ``c - s``: a fractional shift by trigonometric (Fourier)
interpolation, which is exact for a pattern made of the ring's ``C`` lowest harmonics.
The model applies it to its LDA inputs, on the logarithm of the amplitude features, where
the volume conduction of one muscle, ``exp(kappa cos(angle))``, is a pure first harmonic.

:func:`estimate_rotation` finds ``s`` from labelled windows of the new session (one
gesture is enough: the Myo armband's synchronisation gesture): the ``s`` whose back-mapped
class means best match the model's, each feature's pattern taken about its mean over the
ring, so that an overall change of gain or force does not count.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

#: [electrode spacings] the grid of the rotation search, refined to its best point's
#: parabola through its neighbours
SEARCH_STEP = 0.02


@lru_cache(maxsize=64)
def rotation_matrix(channels: int, spacings: float) -> np.ndarray:
    """(C, C) the linear map from a pattern over a ring of ``channels`` electrodes to the
    same pattern rotated by ``spacings`` electrode spacings (``out[c] = in(c - s)``)."""
    k = np.fft.rfftfreq(channels, 1.0 / channels)
    phase = np.exp(-2j * np.pi * k * spacings / channels)
    return np.fft.irfft(np.fft.rfft(np.eye(channels), axis=0) * phase[:, None],
                        n=channels, axis=0)


def rotate(values: np.ndarray, spacings: float) -> np.ndarray:
    """(..., C) patterns over the ring (channels last) rotated by ``spacings``."""
    values = np.asarray(values, dtype=float)
    if spacings == 0.0:
        return values
    return values @ rotation_matrix(values.shape[-1], spacings).T


def normalise(spacings: float, channels: int) -> float:
    """A rotation in ``[0, channels)`` electrode spacings (one turn is ``channels``)."""
    s = float(np.mod(spacings, channels))
    return 0.0 if s >= channels else s


def _pattern(x: np.ndarray) -> np.ndarray:
    """(..., F, C) feature patterns about their mean over the ring."""
    return x - x.mean(axis=-1, keepdims=True)


def mismatch(new_means: np.ndarray, model_means: np.ndarray, spacings: float) -> float:
    """The squared distance between the patterns of the new session's class means (K, F, C)
    mapped back by ``spacings`` and the model's class means (K, F, C), each feature's
    spread over the ring as its unit."""
    back = _pattern(rotate(new_means, spacings))
    ref = _pattern(model_means)
    scale = np.sqrt(np.mean(ref ** 2, axis=(0, 2), keepdims=True)) + 1e-12
    return float(np.sum(((back - ref) / scale) ** 2))


def estimate_rotation(new_means: np.ndarray, model_means: np.ndarray) -> float:
    """The ring's rotation [electrode spacings, in [0, C)] from the new session's class
    means (K, F, C) and the model's means of the same classes (K, F, C), both in the
    model's feature space (log amplitudes): a search over the whole turn, refined."""
    channels = model_means.shape[-1]
    grid = np.arange(0.0, channels, SEARCH_STEP)
    cost = np.array([mismatch(new_means, model_means, s) for s in grid])
    i = int(np.argmin(cost))
    left, mid, right = cost[i - 1], cost[i], cost[(i + 1) % len(grid)]
    curvature = left - 2.0 * mid + right
    step = 0.5 * (left - right) / curvature if curvature > 0 else 0.0
    return normalise(grid[i] + SEARCH_STEP * float(np.clip(step, -1.0, 1.0)), channels)
