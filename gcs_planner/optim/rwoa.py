"""R*WOA (paper §3.2): WOA + RRT* initial population + cosine factor a′ + inertia weight w.

Each improvement is a switch, so the ablation can measure it alone:

* ``init="rrt"``: RRT*-seeded population (§3.2.1, `rrt_init`).
* ``cosine=True``: eq. 28, a′ = a_f + (a_o − a_f)(1 ± |cos((t−1)π/(T−1))|^ε)/2 with "+" for
  t ≤ T/2 and "−" after; a_o = 2, a_f = 0 (paper). The paper gives no value for the decay
  exponent ε (only 0 < ε ≤ 1); we default to ε = 0.5.
* ``inertia``: eq. 30, w = w_min + (w_max − w_min)·arctan(πt/(2T)), w_min = 0.01,
  w_max = 0.82 (paper), applied as x' = w·x* − A·D and x' = w·x* + D·e^{bl}cos(2πl)
  (eq. 31-32; the random-member move, eq. 18, has no w). "rising" is eq. 30 as written
  (0.01 → 0.823); "falling" is its mirror w_max + w_min − w (0.82 → 0.007), the reading of
  the paper's prose ("w is set to a larger value early"); "none" is w = 1.

The defaults are the paper's R*WOA: all three on, w rising.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .choices import Inertia, Init
from .woa import WOA


def cosine_factor(t: int, iters: int, epsilon: float, a_o: float = 2.0, a_f: float = 0.0) -> float:
    """Eq. 28 for iterations t = 1 … T: 2 at t = 1, 1 at mid-run, 0 at t = T."""
    c = abs(np.cos((t - 1) * np.pi / max(iters - 1, 1))) ** epsilon
    sign = 1.0 if t <= 0.5 * iters else -1.0
    return a_f + (a_o - a_f) * (1.0 + sign * c) / 2.0


def arctan_weight(t: int, iters: int, w_min: float = 0.01, w_max: float = 0.82) -> float:
    """Eq. 30: rises from w_min (t = 0) to w_min + (w_max − w_min)·arctan(π/2) ≈ 0.823 (t = T)."""
    return w_min + (w_max - w_min) * float(np.arctan(np.pi * t / (2.0 * iters)))


@dataclass(frozen=True)
class RWOA(WOA):
    init: Init = Init.RRT
    cosine: bool = True
    epsilon: float = 0.5
    inertia: Inertia = Inertia.RISING
    w_min: float = 0.01
    w_max: float = 0.82
    name: ClassVar[str] = "rwoa"

    def __post_init__(self) -> None:
        super().__post_init__()
        try:
            object.__setattr__(self, "inertia", Inertia(self.inertia))  # parsed once (frozen dataclass)
        except ValueError:
            raise ValueError(f"inertia must be one of {tuple(str(m) for m in Inertia)}, not {self.inertia!r}") from None
        if not 0.0 < self.epsilon <= 1.0:
            raise ValueError("epsilon must lie in (0, 1] (paper eq. 28)")

    @property
    def label(self) -> str:
        """'rwoa' for the paper's configuration, otherwise the switches that are on."""
        if (self.init, self.cosine, self.inertia) == ("rrt", True, "rising"):
            return "rwoa"
        parts = ["woa"]
        parts += ["rrt"] if self.init == "rrt" else []
        parts += ["cos"] if self.cosine else []
        parts += [f"w_{self.inertia}"] if self.inertia != "none" else []
        return "+".join(parts)

    def convergence_factor(self, t: int, iters: int) -> float:
        if self.cosine:
            return cosine_factor(t, iters, self.epsilon)
        return super().convergence_factor(t, iters)

    def inertia_weight(self, t: int, iters: int) -> float:
        if self.inertia == "none":
            return 1.0
        w = arctan_weight(t, iters, self.w_min, self.w_max)
        return w if self.inertia == "rising" else self.w_max + self.w_min - w
