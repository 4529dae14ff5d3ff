"""White Gaussian measurement noise at a given signal-to-noise ratio.

For a signal ``x`` of ``N`` samples and an SNR of ``s`` dB the noise is
``N(0, sigma^2)`` with ``sigma^2 = mean(x^2) / 10^(s/10)`` (mean signal power over
the record), drawn from a generator seeded by ``(seed, signal name)``: the same
seed gives the same noise, and adding a signal does not change the others' noise.
"""
from __future__ import annotations

import zlib

import numpy as np

NOISE_STREAM = 2
INPUT_STREAM = 1


def generator(seed: int, stream: int, name: str) -> np.random.Generator:
    """The random generator for one signal and purpose (``stream``)."""
    return np.random.default_rng([int(seed), stream, zlib.crc32(name.encode())])


def noise_sigma(x: np.ndarray, snr_db: float) -> float:
    """Standard deviation giving ``snr_db`` relative to the mean power of ``x``."""
    power = float(np.mean(np.square(x)))
    return float(np.sqrt(power / 10.0 ** (snr_db / 10.0)))


def add_noise(signals: dict[str, np.ndarray], snr_db: dict[str, float | None], seed: int):
    """Noisy copies of ``signals`` and the noise standard deviation used for each.

    Signals whose SNR is ``None`` are copied unchanged (sigma 0).
    """
    noisy, sigmas = {}, {}
    for name, x in signals.items():
        snr = snr_db.get(name)
        if snr is None:
            noisy[name], sigmas[name] = x.copy(), 0.0
            continue
        sigma = noise_sigma(x, snr)
        noisy[name] = x + sigma * generator(seed, NOISE_STREAM, name).standard_normal(x.shape)
        sigmas[name] = sigma
    return noisy, sigmas


def measured_snr_db(clean: np.ndarray, noisy: np.ndarray) -> float:
    """``10 log10(mean(clean^2) / mean((noisy - clean)^2))``."""
    return float(10.0 * np.log10(np.mean(np.square(clean)) / np.mean(np.square(noisy - clean))))
