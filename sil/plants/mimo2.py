"""SPEC 6.9's 2 x 2 MIMO benchmark plant (`mimo2`, adapted from Hou & Jin's MIMO-CFDL example)
and its reference: the Python twin of sil/plants/mimo2_plant.c.

Arithmetic: `math` (libm) and plain float operations in SPEC's order, exactly as the C twin, so
both give the same bits. Mimo2Physics serves it on the one plant server (sil/plants/server.py)
with the m-channel tracking messages (tracker_state_m_t / tracker_command_m_t, m = 2): the plant
process is `python -m sil.plants.tracking --plant mimo2|mimo2-book --form mimo --m 2`.
"""
import math

from sil.transport import lcm_bus as lb

PI = 3.14159265358979323846  # the same double as the C twin's MIMO2_PI (= M_PI)
VARIANTS = ("adapted", "book")


class Mimo2Plant:
    """State x = (x1, x2, x3, x4), 0 at the start of every iteration (so y[1] = 0). Outputs
    (x2, x4) for the adapted variant (relative degree 1), (x1, x3) for the book's."""

    def __init__(self, variant: str = "adapted"):
        if variant not in VARIANTS:
            raise ValueError(f"invalid mimo2 variant {variant!r} (adapted|book)")
        self.variant = variant
        self.x = [0.0, 0.0, 0.0, 0.0]

    def reset(self) -> None:
        self.x = [0.0, 0.0, 0.0, 0.0]

    def step(self, k: int, u) -> tuple:
        """One step k: u[k] = (u1, u2) in, y[k+1] out; every right-hand side uses x(k)."""
        kk = float(k)
        a = 1.0 + 0.1 * math.sin(((2.0 * PI) * kk) / 1500.0)
        b = 1.0 + 0.1 * math.cos(((2.0 * PI) * kk) / 1500.0)
        x1, x2, x3, x4 = self.x
        n1 = (x1 * x1) / (1.0 + x1 * x1) + 0.3 * x2
        n2 = (x1 * x1) / (((1.0 + x2 * x2) + x3 * x3) + x4 * x4) + a * u[0]
        n3 = (x3 * x3) / (1.0 + x3 * x3) + 0.2 * x4
        n4 = (x3 * x3) / (((1.0 + x1 * x1) + x2 * x2) + x4 * x4) + b * u[1]
        self.x = [n1, n2, n3, n4]
        return (n1, n3) if self.variant == "book" else (n2, n4)


def yd_next(k: int) -> tuple:
    """Reference yd[k+1] (2 values) for step k: ((0.25*pi)*k)/100 as SPEC writes it."""
    kk = float(k)
    s2 = 0.25 * math.sin(((0.5 * PI) * kk) / 100.0)
    return ((0.5 + 0.25 * math.cos(((0.25 * PI) * kk) / 100.0)) + s2,
            (0.5 + 0.25 * math.sin(((0.25 * PI) * kk) / 100.0)) + s2)


class Mimo2Physics:
    """The mimo2 plant as the lockstep server's physics: iteration n, step k, outputs y (2
    channels) in tracker_state_m_t; answers tracker_command_m_t with m = 2."""

    who = "tracking plant"
    profile = "tracking"
    requests = ("TrackCmdM",)
    advice = (". Node and plant must be started with the same K, iterations, experiment id and "
              "MFAC family options. Stopping.")
    M = 2

    def __init__(self, variant: str, K: int, iterations: int, experiment_id: str = "",
                 step_us: int = 1000, fam: dict = None):
        self.plant, self.K, self.step_us = Mimo2Plant(variant), K, step_us
        self.text = lb.track_config_text(K, iterations, experiment_id, fam)
        self.hash = lb.fnv1a64(self.text)
        self.yd = [yd_next(k) for k in range(K + 3)]  # yd[k+1] for step k = 0..K+2
        self.n = self.k = 0
        self.y = (0.0, 0.0)
        self.counts = {}

    def ack_info(self):
        return self.n, self.K

    def state(self, seq: int, clock):
        yd = self.yd[self.k] if self.k < len(self.yd) else yd_next(self.k)
        return "TrackStateM", dict(seq=seq, t_us=clock.t_us, iteration=self.n, k=self.k, m=self.M,
                                   y=[self.y[0], self.y[1], 0.0, 0.0],
                                   yd=[yd[0], yd[1], 0.0, 0.0])

    def reset(self, seq: int, iteration: int, clock):
        self.n, self.k, self.y = iteration, 1, (0.0, 0.0)  # x = 0, so y[1] = 0 every iteration
        self.plant.reset()
        clock.tick()
        return self.state(seq, clock)

    def answer(self, name: str, f: dict, clock):
        if f["iteration"] != self.n or f["k"] != self.k or f["k"] < 1 or f["m"] != self.M:
            return None
        self.y = self.plant.step(self.k, (f["u"][0], f["u"][1]))
        self.k += 1
        clock.tick()
        return self.state(f["seq"], clock)
