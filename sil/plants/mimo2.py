"""SPEC 6.9's 2 x 2 MIMO benchmark plant (`mimo2`, adapted from Hou & Jin's MIMO-CFDL example)
and its reference: the Python twin of sil/plants/mimo2_plant.c.

Arithmetic: `math` (libm) and plain float operations in SPEC's order, exactly as the C twin, so
both give the same bits. The plant process that would serve it over LCM or CAN (m channels on
the tracking messages) is not written yet; this module is the model it will run.
"""
import math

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
