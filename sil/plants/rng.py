"""The plants' one portable random generator, twin of sil/plants/plant_rng.h (the same bits for
the same seed): xoshiro256** seeded by splitmix64 at seed XOR (stream + 1) * 0x9E3779B97F4A7C15,
uniforms (next >> 11) * 2^-53, Gaussians by Irwin-Hall (12 uniforms added in order, minus 6.0).
Streams: NOISE 0, DISTURBANCE 1, Y0 2, AK 3 (one per realism option)."""
from __future__ import annotations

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
