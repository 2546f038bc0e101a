"""The one place random numbers and engine seeds come from (no global RNG)."""

from __future__ import annotations

import numpy as np

#: LIGGGHTS refuses seeds that are not primes above 10000.
MIN_ENGINE_SEED = 10_007
MAX_ENGINE_SEED = 2_147_483_647


def rng(seed: int | None) -> np.random.Generator:
    """A fresh generator; the only way code in demcal draws random numbers."""
    return np.random.default_rng(seed)


def is_prime(n: int) -> bool:
    if n < 2:
        return False
    if n % 2 == 0:
        return n == 2
    f = 3
    while f * f <= n:
        if n % f == 0:
            return False
        f += 2
    return True


def next_prime(n: int) -> int:
    """Smallest prime >= n."""
    while not is_prime(n):
        n += 1
    return n


def engine_seeds(seed: int, count: int) -> list[int]:
    """``count`` distinct primes above 10000 derived deterministically from ``seed``.

    A deck needs several seeds (particle template, distribution, insertion); they all
    follow from the run's one seed so that a run is reproducible from its spec.
    """
    generator = rng(seed)
    primes: list[int] = []
    while len(primes) < count:
        candidate = next_prime(int(generator.integers(MIN_ENGINE_SEED, 100_000_000)))
        if candidate not in primes:
            primes.append(candidate)
    return primes
