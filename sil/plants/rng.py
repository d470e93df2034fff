"""The plants' one portable random generator, twin of sil/plants/plant_rng.h (the same bits for
the same seed): xoshiro256** seeded by splitmix64 at seed XOR (stream + 1) * 0x9E3779B97F4A7C15,
uniforms (next >> 11) * 2^-53, Gaussians by Irwin-Hall (12 uniforms added in order, minus 6.0).
Streams: NOISE 0, DISTURBANCE 1, Y0 2, AK 3 (one per realism option).
Realism: the seeded realism options of every plant (tracking, robot, mecanum), drawing from
these streams."""
from __future__ import annotations

import math

M64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
NOISE, DISTURBANCE, Y0, AK = 0, 1, 2, 3
_SCALE = 2.0 ** -53


def _splitmix64(x: int) -> tuple:
    x = (x + GOLDEN) & M64
    z = x
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return x, z ^ (z >> 31)


def _rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (64 - k))) & M64


class Rng:
    """Stream `stream` of seed (0 <= seed < 2^64)."""

    def __init__(self, seed: int, stream: int):
        x = (seed ^ (((stream + 1) * GOLDEN) & M64)) & M64
        s = []
        for _ in range(4):
            x, z = _splitmix64(x)
            s.append(z)
        self.s = s

    def next(self) -> int:
        s0, s1, s2, s3 = self.s
        out = (_rotl((s1 * 5) & M64, 7) * 9) & M64
        t = (s1 << 17) & M64
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = _rotl(s3, 45)
        self.s = [s0, s1, s2, s3]
        return out

    def uniform(self) -> float:
        return float(self.next() >> 11) * _SCALE

    def gauss(self) -> float:
        s = 0.0
        for _ in range(12):
            s += self.uniform()
        return s - 6.0


class Realism:
    """The seeded realism options (issue 21), all off at 0, of every plant; one stream each.
    Tracking plant: the twin of tracking_realism_t in sil/plants/tracking_experiment.h, in its
    order (per iteration: y0, the a(k) factor; per step: the noise of y[k], the disturbance of
    u[k]; then the noise of y[K+1]). Robot and mecanum plants: the *_vec draws, one per axis in
    axis order (x, y[, z]); ak_sigma does not apply to them (no a(k))."""

    KEYS = ("noise_sigma", "disturbance_sigma", "y0_sigma", "ak_sigma")

    def __init__(self, seed: int = 0, noise_sigma: float = 0.0, disturbance_sigma: float = 0.0,
                 y0_sigma: float = 0.0, ak_sigma: float = 0.0):
        if not 0 <= seed < 2 ** 64:
            raise ValueError("seed must be in 0..2^64-1")
        for name, v in zip(self.KEYS, (noise_sigma, disturbance_sigma, y0_sigma, ak_sigma)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0")
        self.noise_sigma, self.disturbance_sigma = noise_sigma, disturbance_sigma
        self.y0_sigma, self.ak_sigma = y0_sigma, ak_sigma
        self.r_noise, self.r_dist = Rng(seed, NOISE), Rng(seed, DISTURBANCE)
        self.r_y0, self.r_ak = Rng(seed, Y0), Rng(seed, AK)

    def active(self) -> bool:
        return any(getattr(self, k) > 0.0 for k in self.KEYS)

    def y0(self) -> float:
        return self.y0_sigma * self.r_y0.gauss() if self.y0_sigma > 0.0 else 0.0

    def a_offset(self) -> float:
        return self.ak_sigma * self.r_ak.gauss() if self.ak_sigma > 0.0 else 0.0

    def measure(self, y: float) -> float:
        return y + self.noise_sigma * self.r_noise.gauss() if self.noise_sigma > 0.0 else y

    def disturb(self, u: float) -> float:
        return u + self.disturbance_sigma * self.r_dist.gauss() if self.disturbance_sigma > 0.0 else u

    def jitter_vec(self, x) -> list:
        """x with the initial-state jitter: x_i + y0_sigma * g per axis (a new list)."""
        if self.y0_sigma > 0.0:
            return [v + self.y0_sigma * self.r_y0.gauss() for v in x]
        return list(x)

    def measure_vec(self, x) -> list:
        """The measured x: x_i + noise_sigma * g per axis (a new list)."""
        if self.noise_sigma > 0.0:
            return [v + self.noise_sigma * self.r_noise.gauss() for v in x]
        return list(x)

    def disturb_vec(self, u) -> list:
        """The applied input: u_i + disturbance_sigma * g per axis (a new list)."""
        if self.disturbance_sigma > 0.0:
            return [v + self.disturbance_sigma * self.r_dist.gauss() for v in u]
        return list(u)
