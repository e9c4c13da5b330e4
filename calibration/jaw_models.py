"""Model forms for the jaw force F(P, l): the paper's Eq. 7 and polynomial surfaces.

Each form gives its prediction, its Jacobian (analytic, so that the statistics do not
depend on a finite-difference step), its stiffness dF/dl and its starting point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from devices.calibration import JawCalibration

PAPER = JawCalibration()
EQ7_START = (PAPER.a, PAPER.b, PAPER.c, PAPER.d, PAPER.e, PAPER.f)
POSITIVE = 1e-9


def _p_power(p: np.ndarray, c3: float) -> tuple[np.ndarray, np.ndarray]:
    """P^c3 and its derivative in c3 (P^c3 ln P, zero at P = 0)."""
    power = np.where(p > 0, np.power(np.where(p > 0, p, 1.0), c3), 0.0)
    log_p = np.log(np.where(p > 0, p, 1.0))
    return power, power * log_p


@dataclass(frozen=True, slots=True)
class Eq7:
    """F = (c1 + c2 P^c3) (c4^(2P) l^2 + c5^P l + c6); k = (c1 + c2 P^c3)(c5^P + 2 c4^(2P) l)."""

    name: str = "eq7"
    form: str = "F = (c1 + c2 P^c3) (c4^(2P) l^2 + c5^P l + c6)"
    names: tuple[str, ...] = ("c1", "c2", "c3", "c4", "c5", "c6")

    def start(self, p: np.ndarray, l_: np.ndarray, f: np.ndarray) -> np.ndarray:
        return np.array(EQ7_START)

    @property
    def bounds(self) -> tuple[list[float], list[float]]:
        inf = np.inf
        return ([-inf, -inf, POSITIVE, POSITIVE, POSITIVE, -inf], [inf] * 6)

    def predict(self, c: np.ndarray, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        power, _ = _p_power(p, c[2])
        return (c[0] + c[1] * power) * (c[3] ** (2 * p) * l_**2 + c[4] ** p * l_ + c[5])

    def jacobian(self, c: np.ndarray, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        power, dpower = _p_power(p, c[2])
        gain = c[0] + c[1] * power
        a4, a5 = c[3] ** (2 * p), c[4] ** p
        shape = a4 * l_**2 + a5 * l_ + c[5]
        return np.column_stack(
            [
                shape,
                power * shape,
                c[1] * dpower * shape,
                gain * 2 * p * c[3] ** (2 * p - 1) * l_**2,
                gain * p * c[4] ** (p - 1) * l_,
                gain,
            ]
        )

    def stiffness(self, c: np.ndarray, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        power, _ = _p_power(p, c[2])
        return (c[0] + c[1] * power) * (c[4] ** p + 2 * c[3] ** (2 * p) * l_)


@dataclass(frozen=True, slots=True)
class PolySurface:
    """F = sum of b_ij P^i l^j over i + j <= degree (a full polynomial surface, e.g. poly22)."""

    degree: int

    @property
    def terms(self) -> tuple[tuple[int, int], ...]:
        d = self.degree
        return tuple(
            (i, j) for total in range(d + 1) for i in range(total, -1, -1) for j in [total - i]
        )

    @property
    def name(self) -> str:
        return f"poly{self.degree}{self.degree}"

    @property
    def form(self) -> str:
        return f"F = sum of b_ij P^i l^j, i + j <= {self.degree}"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f"b{i}{j}" for i, j in self.terms)

    @property
    def bounds(self) -> tuple[list[float], list[float]]:
        n = len(self.terms)
        return ([-np.inf] * n, [np.inf] * n)

    def start(self, p: np.ndarray, l_: np.ndarray, f: np.ndarray) -> np.ndarray:
        solution, *_ = np.linalg.lstsq(self.jacobian(np.zeros(0), p, l_), f, rcond=None)
        return np.asarray(solution)

    def predict(self, c: np.ndarray, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        return np.asarray(self.jacobian(c, p, l_) @ c)

    def jacobian(self, c: np.ndarray, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        return np.column_stack([p**i * l_**j for i, j in self.terms])

    def stiffness(self, c: np.ndarray, p: np.ndarray, l_: np.ndarray) -> np.ndarray:
        cols = [j * p**i * l_ ** (j - 1) if j else np.zeros_like(p) for i, j in self.terms]
        return np.asarray(np.column_stack(cols) @ c)


JawModel = Eq7 | PolySurface
MODELS: dict[str, JawModel] = {m.name: m for m in (Eq7(), PolySurface(2), PolySurface(3))}
