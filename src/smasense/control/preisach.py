"""The discretized Preisach model of seed 004 and its inverse, identified by least squares.

The Preisach plane over the input range is split into ``N`` intervals; its ``N (N + 1) / 2`` cells are
relay hysterons with switch-on threshold ``alpha`` and switch-off threshold ``beta <= alpha``. The output
is ``sum_k mu_k s_k + mu_0`` with hysteron states ``s_k`` in {0, 1}; the weights come from a
(ridge-regularized) least-squares fit to measured input-output data (seed eq. 4). The inverse model, from
displacement to current, is a Preisach model of its own identified with input and output exchanged
(the seed: "the inverse hysteresis can be considered as a kind of hysteretic effect which exchanges the
input with output").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Preisach:
    low: float
    high: float
    n_intervals: int
    weights: np.ndarray | None = None   # (n_hysterons + 1,), the last one the offset

    def __post_init__(self):
        edges = np.linspace(self.low, self.high, self.n_intervals + 1)
        mid = 0.5 * (edges[:-1] + edges[1:])
        a, b = np.meshgrid(np.arange(self.n_intervals), np.arange(self.n_intervals), indexing="ij")
        keep = b <= a
        self.alpha, self.beta = mid[a[keep]], mid[b[keep]]  # switch on at alpha, off at beta
        self.state = np.zeros(len(self.alpha))

    @property
    def n_hysterons(self) -> int:
        return len(self.alpha)

    def reset(self, u0: float | None = None) -> None:
        """All hysterons off (the input at the bottom of its range), or the state after a ramp up to ``u0``."""
        self.state = np.zeros(self.n_hysterons) if u0 is None else (self.alpha <= u0).astype(float)

    def update(self, u: float) -> np.ndarray:
        self.state = np.where(u >= self.alpha, 1.0, np.where(u <= self.beta, 0.0, self.state))
        return self.state

    def __call__(self, u: float) -> float:
        s = self.update(u)
        return float(s @ self.weights[:-1] + self.weights[-1])

    def states(self, u: np.ndarray) -> np.ndarray:
        """Hysteron states for an input sequence, one row per sample (the regression matrix)."""
        self.reset()
        out = np.empty((len(u), self.n_hysterons))
        for k, value in enumerate(u):
            out[k] = self.update(value)
        return out

    def fit(self, u: np.ndarray, y: np.ndarray, ridge: float = 1e-3) -> "Preisach":
        G = np.c_[self.states(np.asarray(u, float)), np.ones(len(u))]
        A = G.T @ G + ridge * len(u) * np.eye(G.shape[1])
        self.weights = np.linalg.solve(A, G.T @ np.asarray(y, float))
        self.reset()
        return self


def identify_inverse(current_mA: np.ndarray, displacement_mm: np.ndarray, n_intervals: int = 40,
                     step: int = 100) -> Preisach:
    """The inverse hysteresis (displacement -> current) from characterization data, every ``step``-th sample."""
    d = np.asarray(displacement_mm, float)[::step]
    i = np.asarray(current_mA, float)[::step]
    return Preisach(float(np.percentile(d, 0.5)), float(np.percentile(d, 99.5)), n_intervals).fit(d, i)


@dataclass
class PreisachMRAC:
    """Seed 004: inverse-Preisach feedforward and model-reference adaptive control by the MIT rule.

    Nominal model ``G0 = b / (s + a)`` of the compensated wire, reference ``Gm = bm / (s + am)``; control
    ``u_adp = theta1 d_d - theta2 d`` (a displacement) goes through the inverse Preisach model to a current.
    MIT rule (eqs. 17-18): ``dtheta1/dt = -gamma e F(d_d)``, ``dtheta2/dt = gamma e F(d)`` with
    ``e = d - d_m`` and ``F = am / (p + am)``; theta starts at perfect model following (eqs. 13-14).
    """

    inverse: Preisach
    a_per_s: float
    b_per_s: float
    am_per_s: float
    bm_per_s: float
    gamma: float
    i_min_mA: float
    i_max_mA: float
    dt_s: float

    def __post_init__(self):
        self.reset()

    def reset(self) -> None:
        self.theta1 = self.bm_per_s / self.b_per_s
        self.theta2 = (self.am_per_s - self.a_per_s) / self.b_per_s
        self.d_m = None
        self.f_target = self.f_d = 0.0
        self.inverse.reset()

    def step(self, target_mm: float, feedback_mm: float) -> float:
        dt = self.dt_s
        if self.d_m is None:
            self.d_m = self.f_target = target_mm
            self.f_d = feedback_mm
        self.d_m += dt * (-self.am_per_s * self.d_m + self.bm_per_s * target_mm)   # reference model
        e = feedback_mm - self.d_m
        k = dt * self.am_per_s
        self.f_target += k * (target_mm - self.f_target)   # am / (p + am) filters
        self.f_d += k * (feedback_mm - self.f_d)
        self.theta1 -= dt * self.gamma * e * self.f_target
        self.theta2 += dt * self.gamma * e * self.f_d
        u_adp = self.theta1 * target_mm - self.theta2 * feedback_mm
        i = self.inverse(u_adp)
        return float(min(max(i, self.i_min_mA), self.i_max_mA))
