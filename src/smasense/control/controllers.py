"""Position controllers of the four seed papers; each maps (target, feedback) [mm] to a current [mA].

Every controller is stepped once per 1 kHz tick by the closed-loop runner and saturates its output to
the wire's current range ``[i_min_mA, i_max_mA]``.

- :class:`PIFeedforward` (main seed, eqs. 7-9): ``i = sat(i_PI + i_ff)``, forward-Euler PI with
  anti-windup, a feedforward i(D) fitted to the characterization data (the seed's cubic, or the least-squares
  line where the cubic does not beat it: ``smasense.control.inverse_scores.choose_feedforward``).
- :class:`SlidingModeNNInverse` (seed 001, eqs. 1-4): neural-network inverse feedforward with a
  direction tag (and the velocity), PD on the sliding variable ``r = de/dt + lambda e``, smooth robust term
  ``-rho tanh(a r)`` and the first-order feedforward ``k_f (T dy_d/dt + y_d)``.
- :class:`NNDirectOnline` (seed 003): three error inputs, four sigmoid hidden neurons, a sigmoid output,
  back-propagation online with the sign of the plant Jacobian, no pre-training.
- ``smasense.control.preisach.PreisachMRAC`` (seed 004): inverse Preisach feedforward and MRAC (MIT rule).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from smasense.control.inverse_features import TAG_DEADBAND_FRACTION_OF_STROKE, MotionFeatures, motion_features
from smasense.nets.baselines import LinearBaseline


# Below ~0.1 mm the wire has not started to transform: any current from the sensing level to the start of the
# transformation leaves D at its rest value, so i(D) is not a function there and no inverse model is fitted to it
# (the controllers never target it: the scenarios' targets start at 0.1 x the stroke, conf/scenario/).
INVERSE_D_MIN_MM = 0.1


def fit_cubic_feedforward(current_mA: np.ndarray, displacement_mm: np.ndarray, d_min_mm: float = INVERSE_D_MIN_MM,
                          bins: int = 40) -> np.ndarray:
    """Cubic ``i(D)`` through the average of the heating and cooling branches of characterization data
    (the seed's eq. 8 is such a fit). Returns polynomial coefficients, highest power first.

    A steady-state map: on the simulated wires it does no better than a straight line in the tracked band on
    held-out data (no function of D does: the current there depends on the motion's history and rate,
    :mod:`smasense.control.inverse_features`), so the PI loop uses it only where it beats the line
    (``inverse_scores.choose_feedforward``); models that know the history predict the current better but
    track worse as the PI loop's feedforward (scripts/diagnose_inverse_models.py)."""
    d = np.asarray(displacement_mm, dtype=float)
    i = np.asarray(current_mA, dtype=float)
    rising = np.gradient(d) > 0
    edges = np.linspace(d_min_mm, np.percentile(d, 99.5), bins + 1)
    centres, means = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (d >= lo) & (d < hi)
        up, down = inside & rising, inside & ~rising
        if up.sum() > 20 and down.sum() > 20:
            centres.append(0.5 * (lo + hi))
            means.append(0.5 * (i[up].mean() + i[down].mean()))
    if len(centres) < 5:
        raise ValueError("not enough heating and cooling data to fit the feedforward")
    return np.polyfit(centres, means, 3)


def fit_linear_feedforward(current_mA: np.ndarray, displacement_mm: np.ndarray,
                           band_mm: tuple[float, float]) -> np.ndarray:
    """The least-squares line ``i(D)`` through the characterization samples whose displacement lies in
    ``band_mm``: the very linear baseline the inverse models are scored beside
    (``smasense.control.inverse_scores.score_one``), as polynomial coefficients (mA/mm, mA)."""
    d = np.asarray(displacement_mm, dtype=float)
    i = np.asarray(current_mA, dtype=float)
    inside = (d >= band_mm[0]) & (d <= band_mm[1])
    line = LinearBaseline.fit(d[inside, None], i[inside])
    return np.array([line.coef[0], line.intercept])


@dataclass
class PIFeedforward:
    """Seed eqs. (7)-(9), gains in mA/mm, mA/(mm s) and 1/s."""

    kp: float
    ki: float
    ka: float
    feedforward: np.ndarray  # polynomial i(D) coefficients, highest power first, mA of mm
    i_min_mA: float
    i_max_mA: float
    dt_s: float
    integral: float = 0.0

    def __post_init__(self):
        self._ff = tuple(float(c) for c in self.feedforward)

    def reset(self) -> None:
        self.integral = 0.0

    def step(self, target_mm: float, feedback_mm: float) -> float:
        e = target_mm - feedback_mm
        i_ff = 0.0
        for c in self._ff:  # Horner, highest power first
            i_ff = i_ff * target_mm + c
        i_pi = self.kp * e + self.integral
        u = i_pi + i_ff
        i = min(max(u, self.i_min_mA), self.i_max_mA)
        # forward Euler: I += Ts (ki e - ka (i_PI + i_ff - sat(...)))
        self.integral += self.dt_s * (self.ki * e - self.ka * (u - i))
        return i


class TinyMLP:
    """A tansig MLP (numpy forward) for the inverse model of seed 001: a feature matrix -> current."""

    def __init__(self, weights: list[tuple[np.ndarray, np.ndarray]], x_mean, x_std, y_mean, y_std):
        self.weights, self.x_mean, self.x_std, self.y_mean, self.y_std = weights, x_mean, x_std, y_mean, y_std

    def __call__(self, x: np.ndarray) -> np.ndarray:
        h = (np.atleast_2d(x) - self.x_mean) / self.x_std
        for k, (W, b) in enumerate(self.weights):
            h = h @ W.T + b
            if k < len(self.weights) - 1:
                h = np.tanh(h)
        return h[:, 0] * self.y_std + self.y_mean


@dataclass(frozen=True)
class NNInverse:
    """Seed 001's inverse network on the motion features of :mod:`smasense.control.inverse_features`:
    displacement, direction tag (dead band ``deadband_mm``) and velocity, the inputs it is fitted and scored on."""

    net: TinyMLP
    deadband_mm: float
    dt_s: float

    def features(self, d_mm: np.ndarray) -> np.ndarray:
        return motion_features(d_mm, self.deadband_mm, self.dt_s)

    def predict(self, d_mm: np.ndarray) -> np.ndarray:
        """The current [mA] along a displacement sequence (features from its whole history)."""
        return self.net(self.features(d_mm))

    def online(self) -> MotionFeatures:
        """The features one tick at a time, for a controller that evaluates the network at its target."""
        return MotionFeatures(self.deadband_mm, self.dt_s)


def train_inverse_model(current_mA: np.ndarray, displacement_mm: np.ndarray, hidden=(4, 5), max_steps: int = 3000,
                        seed: int = 0, max_samples: int = 200_000, d_min_mm: float = INVERSE_D_MIN_MM,
                        val_fraction: float = 0.2, eval_every: int = 100, patience: int | None = None,
                        min_improvement: float = 1e-3, dt_s: float = 1e-3) -> NNInverse:
    """Seed 001's inverse network: two tansig hidden layers of 4 and 5 neurons, output current; inputs the
    displacement, the direction tag (+1 rising, -1 falling) and, beyond the seed, the velocity (the rate the wire
    transforms at decides how much current it takes: ``inverse_features``); trained on characterization data
    sampled every ``dt_s`` where the wire moves (D >= ``d_min_mm``: below it i(D) is not a function).

    Adam on mini-batches, its rate annealed (cosine) from 1e-2 to 0 over ``max_steps``: the last ``val_fraction``
    of the (time-ordered) data is held out, its loss checked every ``eval_every`` steps, and the best weights kept;
    with ``patience``, training stops once that loss has not improved by ``min_improvement`` (relative) for
    ``patience`` checks. By default it runs every step: the annealed rate keeps lowering the loss to the end, and
    on type 2 a patience of 8 checks stopped it at 0.83 x the linear fit against 0.77 x run through. (A fixed
    300 steps at a constant rate stopped far short of convergence: the network lost to a linear fit.)"""
    import torch

    d = np.asarray(displacement_mm, float)
    deadband_mm = TAG_DEADBAND_FRACTION_OF_STROKE * float(np.nanpercentile(d, 99.9))
    x = motion_features(d, deadband_mm, dt_s)  # from the whole sequence, before any selection
    y = np.asarray(current_mA, float)
    moving = d >= d_min_mm
    if moving.sum() < 100:
        raise ValueError(f"only {moving.sum()} samples at D >= {d_min_mm} mm: not enough to fit the NN inverse")
    x, y = x[moving], y[moving]
    step = max(1, len(x) // max_samples)
    x, y = x[::step], y[::step]
    n_fit = int(round(len(x) * (1.0 - val_fraction)))
    xm, xs = x[:n_fit].mean(0), x[:n_fit].std(0) + 1e-9
    ym, ys = y[:n_fit].mean(), y[:n_fit].std() + 1e-9
    torch.manual_seed(seed)
    layers, n_in = [], x.shape[1]
    for h in hidden:
        layers += [torch.nn.Linear(n_in, h), torch.nn.Tanh()]
        n_in = h
    layers.append(torch.nn.Linear(n_in, 1))
    net = torch.nn.Sequential(*layers)
    X = torch.tensor((x - xm) / xs, dtype=torch.float32)
    Y = torch.tensor((y - ym) / ys, dtype=torch.float32)[:, None]
    X_fit, Y_fit, X_val, Y_val = X[:n_fit], Y[:n_fit], X[n_fit:], Y[n_fit:]
    opt = torch.optim.Adam(net.parameters(), lr=1e-2)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(opt, max_steps)
    gen = torch.Generator().manual_seed(seed)
    best, best_state, stale = float("inf"), None, 0
    for k in range(1, max_steps + 1):
        idx = torch.randint(0, len(X_fit), (4096,), generator=gen)
        opt.zero_grad()
        loss = torch.mean((net(X_fit[idx]) - Y_fit[idx]) ** 2)
        loss.backward()
        opt.step()
        schedule.step()
        if k % eval_every == 0 or k == max_steps:
            with torch.no_grad():
                val = float(torch.mean((net(X_val) - Y_val) ** 2)) if len(X_val) else float(loss)
            if val < best * (1.0 - min_improvement):
                best, stale = val, 0
                best_state = {n: t.detach().clone() for n, t in net.state_dict().items()}
            else:
                stale += 1
                if patience is not None and stale >= patience:
                    break
    net.load_state_dict(best_state)
    weights = [(m.weight.detach().double().numpy(), m.bias.detach().double().numpy())
               for m in net if isinstance(m, torch.nn.Linear)]
    return NNInverse(TinyMLP(weights, xm, xs, ym, ys), deadband_mm, float(dt_s))


@dataclass
class SlidingModeNNInverse:
    """Seed 001 eq. (3): ``i = i_NN + i_f - k_D r - rho tanh(a r)`` with ``r = de/dt + lambda e``,
    ``e = y - y_d`` and ``i_f = k_f (T dy_d/dt + y_d)`` (eq. 4); gains in mA and mm."""

    inverse: NNInverse
    lam_per_s: float
    k_d_mA_s_per_mm: float
    rho_mA: float
    a_per_mm_per_s: float
    k_f_mA_per_mm: float
    T_s: float
    i_min_mA: float
    i_max_mA: float
    dt_s: float
    derivative_tau_s: float = 0.02  # first-order filter on the error derivative (1 kHz noise)
    _prev_e: float | None = None
    _prev_target: float | None = None
    _de: float = 0.0
    _dyd: float = 0.0

    def __post_init__(self):
        self._features = self.inverse.online()

    def reset(self) -> None:
        self._prev_e = self._prev_target = None
        self._de = self._dyd = 0.0
        self._features.reset()

    def step(self, target_mm: float, feedback_mm: float) -> float:
        e = feedback_mm - target_mm
        alpha = self.dt_s / (self.derivative_tau_s + self.dt_s)
        if self._prev_e is not None:
            self._de += alpha * ((e - self._prev_e) / self.dt_s - self._de)
            self._dyd += alpha * ((target_mm - self._prev_target) / self.dt_s - self._dyd)
        self._prev_e, self._prev_target = e, target_mm
        r = self._de + self.lam_per_s * e
        i_nn = float(self.inverse.net(np.array(self._features.step(target_mm)))[0])  # the target's motion
        i_f = self.k_f_mA_per_mm * (self.T_s * self._dyd + target_mm)
        i = i_nn + i_f - self.k_d_mA_s_per_mm * r - self.rho_mA * np.tanh(self.a_per_mm_per_s * r)
        return float(min(max(i, self.i_min_mA), self.i_max_mA))


@dataclass
class NNDirectOnline:
    """Seed 003: inputs e(t), e(t - T), e(t - 2T) (a three-element sliding window of the error
    ``e = y_d - y``), four sigmoid hidden neurons, one sigmoid output scaled to the current range. The
    weights start small and random (no pre-training) and learn online by eqs. (13)-(14), where the unknown
    plant derivative is replaced by its sign: a control signal below the one required leaves a positive
    error, so ``sgn(de_y/de_u) = +1``. The learning rate decays from ``eta`` to ``eta_final``."""

    i_min_mA: float
    i_max_mA: float
    dt_s: float
    eta: float = 4.0
    eta_final: float = 0.2
    eta_decay_s: float = 30.0
    error_scale_per_mm: float = 2.0   # c of the sigmoid on the inputs: errors of ~0.5 mm use its slope
    window_step_s: float = 0.05
    update_every: int = 10
    seed: int = 0
    w: np.ndarray = field(init=False)
    v: np.ndarray = field(init=False)
    _history: list = field(init=False)
    _t: float = field(init=False)
    _k: int = field(init=False)

    def __post_init__(self):
        self.reset()

    def reset(self) -> None:
        rng = np.random.default_rng(self.seed)
        self.w = rng.normal(0.0, 0.1, (4, 4))   # hidden x (3 inputs + bias)
        self.v = rng.normal(0.0, 0.1, 5)        # output x (4 hidden + bias)
        self._history = []
        self._t, self._k = 0.0, 0

    def _inputs(self) -> np.ndarray:
        lag = max(1, int(round(self.window_step_s / self.dt_s)))
        h = self._history
        pick = [h[-1], h[-1 - lag] if len(h) > lag else 0.0, h[-1 - 2 * lag] if len(h) > 2 * lag else 0.0]
        return np.array([*(self.error_scale_per_mm * np.asarray(pick)), 1.0])

    def step(self, target_mm: float, feedback_mm: float) -> float:
        e = target_mm - feedback_mm
        self._history.append(e)
        if len(self._history) > 4096:
            del self._history[:2048]
        x = self._inputs()
        hidden = 1.0 / (1.0 + np.exp(-(self.w @ x)))
        hb = np.r_[hidden, 1.0]
        u = 1.0 / (1.0 + np.exp(-(self.v @ hb)))
        self._k += 1
        self._t += self.dt_s
        if self._k % self.update_every == 0:
            eta = self.eta_final + (self.eta - self.eta_final) * np.exp(-self._t / self.eta_decay_s)
            # eqs. (13)-(14): the plant Jacobian's sign replaces de_y/de_u (positive current gain)
            delta1 = e * u * (1.0 - u)
            delta2 = delta1 * self.v[:4] * hidden * (1.0 - hidden)
            self.v += eta * delta1 * hb
            self.w += eta * np.outer(delta2, x)
        return float(self.i_min_mA + (self.i_max_mA - self.i_min_mA) * u)
