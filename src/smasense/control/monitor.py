"""The plausibility monitor of the self-sensing estimate, and how it is measured as a detector.

Per tick it checks what the estimator can be trusted with (DESIGN section 10):

- the estimate is finite and inside the displacement range of the training data;
- the filtered R and P are inside their training ranges (an input the network never saw);
- an estimate held stale (current below the sensing threshold: the C front end holds the last R) for longer
  than ``max_stale_s``: the wire moves while the estimate does not;
- the estimate does not jump faster than the actuator can move;
- the estimate agrees, within a tolerance, with a second estimate (a wrong estimator with in-range inputs
  disagrees with it): a least-squares fit of D on the fast- and slow-filtered R and P and, optionally
  (``hysteresis_intervals`` > 0 in ``calibrate``), on the states of a Preisach model (seed 004's relay
  hysterons) driven by the electrical power filtered with the wire's thermal time constant (a first-order
  thermal observer: the power's history is the wire's temperature history, the hysterons its transformation
  history). The hysteresis terms tell heating from cooling at the same R and P: on the characterization
  validation split (type 1, profile full) they cut the second estimate's RMSE from 0.068 to 0.021 mm. In the
  closed loop they did not hold: the loop's minor loops, another ambient or preload bias the Preisach model
  (+0.05 to +0.09 mm mean error under PI + feedforward with the laser), and the monitor's false alarms rose
  (pooled 15.8 % to 18.8 % of ticks on 36 reduced runs with the sweep's NN10). With closed-loop runs in the
  calibration data (as the aggregate stage's hold) the bias goes (paper_multisine: 0.065 -> 0.031 mm RMSE) and
  the monitor moves along its trade-off, recall 0.07 -> 0.33 but false alarms 0.9 % -> 7.7 % of ticks
  (docs/measurements/tune_objective_reduced/monitor_*), neither at the targets; the pipeline's default keeps them off
  (closedloop.monitor.hysteresis_intervals: 0), the false alarms within 1 %.

The first three and the jump flag at once; the R, P range and the disagreement flag when they last
``debounce_s`` (one noisy R sample is not a wrong estimate). Ranges and the second estimate come from the
estimator's training split; the margins and the tolerance are calibrated on the validation split
(``calibrate``): the smallest ones that hold ``quantile`` of its samples. A flagged tick, and ``holdoff_s``
after it, runs the loop on the fallback (``FALLBACKS``): by default the open-loop feedforward current of the
target, bounded (a steady-state current the wire reaches without exceeding its temperature limit).

One tick function (``monitor_tick``, numba) serves the Python runner and the compiled loop alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

ERROR_THRESHOLD_MM = 0.1  # an estimate wrong by more than this is one the monitor should flag (issue 13)

# what the loop does on an untrusted tick:
# feedforward: the open-loop feedforward current of the target, bounded;
# second_estimate: the controller keeps running on the monitor's second estimate, its current capped at
#   fallback_max_mA (feedforward while that estimate is undefined);
# none: a diagnostic monitor that flags but never takes the loop over
FALLBACKS = ("none", "feedforward", "second_estimate")
FALLBACK_NONE, FALLBACK_FEEDFORWARD, FALLBACK_SECOND = range(3)

# parameter vector layout (monitor_tick reads it by index)
(M_R_LO, M_R_HI, M_P_LO, M_P_HI, M_D_LO, M_D_HI, M_MAX_STEP, M_I_SENSE, M_MAX_STALE, M_HOLDOFF, M_ALPHA,
 M_ALPHA_SLOW, M_LIN0, M_LINR, M_LINP, M_LINRS, M_LINPS, M_LIN_TOL, M_DEBOUNCE, M_ALPHA_THERMAL, M_N_HYST,
 N_MONITOR_PARAMS) = range(22)
# ... followed by the hysterons' switch-on thresholds (W), switch-off thresholds (W) and weights (mm), M_N_HYST each
# state vector layout; S_N_* count the ticks each check failed on (the evidence of which check fires);
# S_U: the power filtered with the thermal time constant (the hysterons' input); then the hysterons' states
(S_PREV, S_HOLD, S_STALE, S_R, S_P, S_RS, S_PS, S_BAD_RUN, S_FLAGS, S_N_RANGE_D, S_N_RANGE_RP, S_N_STALE,
 S_N_LINEAR, S_N_STEP, S_U, N_MONITOR_STATE) = range(16)
CHECK_COUNTS = {"estimate_range": S_N_RANGE_D, "R_P_range": S_N_RANGE_RP, "stale": S_N_STALE,
                "linear_disagreement": S_N_LINEAR, "step": S_N_STEP}


@njit(cache=True)
def linear_estimate(p, s):
    """The independent second estimate (mm), linear in its weights: the fast- and slow-filtered R and P and the
    hysterons' states; NaN before the first sample above the sensing current."""
    d = (p[M_LIN0] + p[M_LINR] * s[S_R] + p[M_LINP] * s[S_P] + p[M_LINRS] * s[S_RS]
         + p[M_LINPS] * s[S_PS])
    n = int(p[M_N_HYST])
    w0 = N_MONITOR_PARAMS + 2 * n
    for j in range(n):
        d += p[w0 + j] * s[N_MONITOR_STATE + j]
    return d


@njit(cache=True)
def _thermal_hysteresis(p, s, P_W):
    """The Preisach model's input (the power through the thermal filter) and its relays, one tick."""
    if np.isnan(s[S_U]):
        s[S_U] = P_W
    else:
        s[S_U] += p[M_ALPHA_THERMAL] * (P_W - s[S_U])
    u = s[S_U]
    n = int(p[M_N_HYST])
    for j in range(n):
        if u >= p[N_MONITOR_PARAMS + j]:
            s[N_MONITOR_STATE + j] = 1.0
        elif u <= p[N_MONITOR_PARAMS + n + j]:
            s[N_MONITOR_STATE + j] = 0.0


@njit(cache=True)
def monitor_tick(p, s, est, v_V, i_mA):
    """One tick: updates the state ``s``; returns (flagged now, estimate trusted now).

    A finite, in-range estimate that does not jump and is not held stale too long is checked further by the
    R, P ranges and the disagreement with the second estimate; these two must fail ``debounce`` ticks in a
    row to flag (one noisy sample of R is not a wrong estimate)."""
    bad_now = not np.isfinite(est) or est < p[M_D_LO] or est > p[M_D_HI]
    s[S_N_RANGE_D] += bad_now
    if np.isfinite(v_V) and np.isfinite(i_mA):  # the power is measured at any current (R is not)
        _thermal_hysteresis(p, s, v_V * i_mA * 1e-3)
    if np.isfinite(v_V) and np.isfinite(i_mA) and i_mA >= p[M_I_SENSE]:
        R = v_V / (i_mA * 1e-3)
        P = v_V * i_mA * 1e-3
        if np.isnan(s[S_R]):
            s[S_R], s[S_P], s[S_RS], s[S_PS] = R, P, R, P
        else:
            s[S_R] += p[M_ALPHA] * (R - s[S_R])
            s[S_P] += p[M_ALPHA] * (P - s[S_P])
            s[S_RS] += p[M_ALPHA_SLOW] * (R - s[S_RS])
            s[S_PS] += p[M_ALPHA_SLOW] * (P - s[S_PS])
        s[S_STALE] = 0.0
    else:
        s[S_STALE] += 1.0
        if s[S_STALE] > p[M_MAX_STALE]:
            bad_now = True
            s[S_N_STALE] += 1.0
    if not np.isnan(s[S_PREV]) and abs(est - s[S_PREV]) > p[M_MAX_STEP]:
        bad_now = True
        s[S_N_STEP] += 1.0
    s[S_PREV] = est
    suspect = False
    if not np.isnan(s[S_R]):
        Rf, Pf = s[S_R], s[S_P]
        if Rf < p[M_R_LO] or Rf > p[M_R_HI] or Pf < p[M_P_LO] or Pf > p[M_P_HI]:
            suspect = True
            s[S_N_RANGE_RP] += 1.0
        if np.isfinite(est) and s[S_STALE] == 0.0 and abs(est - linear_estimate(p, s)) > p[M_LIN_TOL]:
            suspect = True
            s[S_N_LINEAR] += 1.0
    s[S_BAD_RUN] = s[S_BAD_RUN] + 1.0 if suspect else 0.0
    if bad_now or s[S_BAD_RUN] > p[M_DEBOUNCE]:
        s[S_FLAGS] += 1.0
        s[S_HOLD] = p[M_HOLDOFF]
        return True, False
    if s[S_HOLD] > 0:
        s[S_HOLD] -= 1.0
        return False, False
    return False, True


def fresh_state(n_hysterons: int = 0) -> np.ndarray:
    s = np.zeros(N_MONITOR_STATE + n_hysterons)
    s[[S_PREV, S_R, S_P, S_RS, S_PS, S_U]] = np.nan
    return s


@dataclass
class PlausibilityMonitor:
    """The monitor's settings (see the module docstring); ``fallback_mA(target)`` is the safe current."""

    R_range_ohm: tuple[float, float]
    P_range_W: tuple[float, float]
    max_rate_mm_per_s: float
    fallback_mA: float                      # the fallback's lower bound (the sensing current: R stays defined)
    holdoff_s: float
    dt_s: float
    min_current_mA: float = 2.0             # the sensing threshold of the C front end (features.low_current)
    d_range_mm: tuple[float, float] = (-np.inf, np.inf)
    max_stale_s: float = np.inf
    filter_tau_s: float = 0.02
    slow_filter_tau_s: float = 0.3          # the second estimate's slow R, P (the wire's thermal lag)
    # the second estimate: D ~ c0 + cR R + cP P + cRs Rs + cPs Ps (mm, mm/ohm, mm/W; s: the slow filter)
    linear: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0)
    linear_tolerance_mm: float = np.inf
    # the second estimate's hysteresis (``calibrate``'s "hysteresis"): {"thermal_tau_s", "alpha_W", "beta_W",
    # "weights_mm"}; None: R and P terms alone
    hysteresis: dict | None = None
    debounce_s: float = 0.0                 # the R, P range and disagreement checks must fail this long to flag
    fallback_feedforward: tuple[float, ...] = ()         # the PI loop's i(D), highest power first; () = fallback_mA
    fallback_max_mA: float = np.inf
    fallback: str = "feedforward"           # one of FALLBACKS
    flags: int = 0

    def __post_init__(self):
        if self.fallback not in FALLBACKS:
            raise ValueError(f"unknown monitor fallback {self.fallback!r}; choices: {', '.join(FALLBACKS)}")
        self.params = self.to_array()
        self.state = fresh_state(self.n_hysterons)

    @property
    def n_hysterons(self) -> int:
        return len(self.hysteresis["weights_mm"]) if self.hysteresis else 0

    def to_array(self) -> np.ndarray:
        n = self.n_hysterons
        p = np.empty(N_MONITOR_PARAMS + 3 * n)
        p[[M_R_LO, M_R_HI]] = self.R_range_ohm
        p[[M_P_LO, M_P_HI]] = self.P_range_W
        p[[M_D_LO, M_D_HI]] = self.d_range_mm
        p[M_MAX_STEP] = self.max_rate_mm_per_s * self.dt_s
        p[M_I_SENSE] = self.min_current_mA
        p[M_MAX_STALE] = self.max_stale_s / self.dt_s
        p[M_HOLDOFF] = int(self.holdoff_s / self.dt_s)
        p[M_ALPHA] = self.dt_s / (self.filter_tau_s + self.dt_s)
        p[M_ALPHA_SLOW] = self.dt_s / (self.slow_filter_tau_s + self.dt_s)
        lin = tuple(self.linear) + (0.0,) * (5 - len(self.linear))  # (c0, cR, cP) alone: no slow terms
        p[[M_LIN0, M_LINR, M_LINP, M_LINRS, M_LINPS]] = lin
        p[M_LIN_TOL] = self.linear_tolerance_mm
        p[M_DEBOUNCE] = int(round(self.debounce_s / self.dt_s))
        p[M_N_HYST] = n
        p[M_ALPHA_THERMAL] = self.dt_s / (self.hysteresis["thermal_tau_s"] + self.dt_s) if self.hysteresis else 0.0
        if n:
            h = self.hysteresis
            p[N_MONITOR_PARAMS:] = np.r_[h["alpha_W"], h["beta_W"], h["weights_mm"]]
        return p

    def reset(self) -> None:
        self.state = fresh_state(self.n_hysterons)
        self.flags = 0

    def check(self, estimate_mm: float, v_V: float, i_mA: float) -> bool:
        """True if the estimate is usable now."""
        _, trusted = monitor_tick(self.params, self.state, float(estimate_mm), float(v_V), float(i_mA))
        self.flags = int(self.state[S_FLAGS])
        return bool(trusted)

    def check_counts(self) -> dict[str, int]:
        """Ticks each check failed on since the last reset (a tick can fail several)."""
        return {name: int(self.state[k]) for name, k in CHECK_COUNTS.items()}

    def feedback_mm(self, estimate_mm: float, trusted: bool) -> float:
        """What the controller sees this tick: the estimate, or on an untrusted tick the second estimate
        (fallback ``second_estimate``, once defined)."""
        if not trusted and self.fallback == "second_estimate":
            second = float(linear_estimate(self.params, self.state))
            if np.isfinite(second):
                return second
        return estimate_mm

    def command_mA(self, controller_mA: float, target_mm: float, trusted: bool) -> float:
        """The current applied this tick: the controller's, or the fallback's on an untrusted tick."""
        if trusted or self.fallback == "none":
            return controller_mA
        if self.fallback == "second_estimate" and np.isfinite(linear_estimate(self.params, self.state)):
            return float(min(controller_mA, self.fallback_max_mA))
        return self.fallback_current_mA(target_mm)

    def fallback_current_mA(self, target_mm: float) -> float:
        """The open-loop feedforward current of the target, within [fallback_mA, fallback_max_mA]."""
        i = 0.0 if self.fallback_feedforward else self.fallback_mA
        for c in self.fallback_feedforward:
            i = i * target_mm + c
        return float(min(max(i, self.fallback_mA), self.fallback_max_mA))


# ---- calibration from the training and validation splits -----------------------------------------------------

def calibration_params(dt_s: float, tau_s: float, i_sense_mA: float, slow_tau_s: float = 0.3,
                       hysteresis: dict | None = None) -> np.ndarray:
    """A monitor's parameter vector with every check open: for running its filters over a recorded run."""
    monitor = PlausibilityMonitor((-np.inf, np.inf), (-np.inf, np.inf), np.inf, 0.0, 0.0, dt_s,
                                  min_current_mA=i_sense_mA, filter_tau_s=tau_s, slow_filter_tau_s=slow_tau_s,
                                  hysteresis=hysteresis)
    return monitor.params


def filtered_R_P(v_V: np.ndarray, i_mA: np.ndarray, dt_s: float, tau_s: float, i_sense_mA: float,
                 segment: np.ndarray | None = None, slow_tau_s: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """The monitor's filtered R, P, slow R, slow P over a recorded run (the same recursion as
    ``monitor_tick``) as an (n, 4) array, and a mask that is True where the current was above the sensing
    threshold (R defined, not held)."""
    run = run_filters(calibration_params(dt_s, tau_s, i_sense_mA, slow_tau_s), v_V, i_mA, segment)
    return run[0][:, :4], run[1]


def run_filters(p: np.ndarray, v_V: np.ndarray, i_mA: np.ndarray, segment: np.ndarray | None = None,
                stride: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``monitor_tick``'s recursion over a recorded run: (filtered R, P, slow R, slow P and the thermally
    filtered power, the hysterons' input (n, 5); the mask of
    ticks with R defined and not held; the second estimate of ``p`` per tick; the hysterons' states every
    ``stride``-th tick (none with 0))."""
    n_hyst = int(p[M_N_HYST])
    seg = np.zeros(len(v_V), np.int64) if segment is None else np.asarray(segment, np.int64)
    return _filter_run(p, fresh_state(n_hyst), np.asarray(v_V, float), np.asarray(i_mA, float), seg, int(stride))


@njit(cache=True)
def _filter_run(p, s, v, i, segment, stride):
    n = v.shape[0]
    n_hyst = int(p[M_N_HYST])
    features, ok, second = np.empty((n, 5)), np.zeros(n, np.bool_), np.empty(n)
    states = np.empty(((n + stride - 1) // stride if stride else 0, n_hyst))
    for k in range(n):
        if k > 0 and segment[k] != segment[k - 1]:  # a new recording: its filters and relays start afresh
            s[S_R] = s[S_P] = s[S_RS] = s[S_PS] = s[S_U] = np.nan
            s[N_MONITOR_STATE:] = 0.0
        monitor_tick(p, s, 0.0, v[k], i[k])
        for c, index in enumerate((S_R, S_P, S_RS, S_PS, S_U)):
            features[k, c] = s[index]
        ok[k] = s[S_STALE] == 0.0 and not np.isnan(s[S_R])
        second[k] = linear_estimate(p, s)
        if stride and k % stride == 0:
            states[k // stride] = s[N_MONITOR_STATE:]
    return features, ok, second, states


def _margin(lo: float, hi: float, x: np.ndarray, quantile: float) -> float:
    """The smallest widening of [lo, hi] that holds ``quantile`` of the validation values ``x``."""
    exceed = np.maximum(np.maximum(lo - x, x - hi), 0.0)
    return float(np.quantile(exceed, quantile)) if len(x) else 0.0


def _least_squares(X: np.ndarray, y: np.ndarray, ridge: float = 1e-6) -> np.ndarray:
    """(intercept, coefficients) of y ~ X: normal equations on standardized columns with a tiny ridge (hysterons
    that never switch in the training data are constant columns; an SVD of the whole matrix costs 10x more)."""
    mean, scale = X.mean(axis=0), X.std(axis=0)
    scale[scale == 0] = 1.0
    Z = (X - mean) / scale
    w = np.linalg.solve(Z.T @ Z + ridge * len(y) * np.eye(Z.shape[1]), Z.T @ (y - y.mean())) / scale
    return np.r_[y.mean() - mean @ w, w]


def calibrate(train: dict[str, np.ndarray], val: dict[str, np.ndarray], dt_s: float, tau_s: float,
              i_sense_mA: float, quantile: float, slow_tau_s: float = 0.3, thermal_tau_s: float | None = None,
              hysteresis_intervals: int = 0, tolerance_quantile: float | None = None, fit_stride: int = 25) -> dict:
    """Ranges and the second estimate from ``train``, margins and its tolerance from ``val``.

    ``train`` and ``val``: arrays ``v_V``, ``i_mA``, ``d_mm`` (the true displacement), ``segment``.
    The second estimate is a least-squares fit on (R, P, slow R, slow P) and, with ``hysteresis_intervals`` > 0,
    the states of a Preisach plane of that many intervals over the training range of the power filtered with
    ``thermal_tau_s`` (the wire's thermal time constant), every ``fit_stride``-th training tick; its tolerance is
    the ``tolerance_quantile`` (default ``quantile``) of its absolute error on ``val``, computed by the
    monitor's own recursion.
    """
    from smasense.control.preisach import Preisach

    hysteresis = None
    if hysteresis_intervals:
        if not thermal_tau_s or thermal_tau_s <= 0:
            raise ValueError("the monitor's hysteresis needs the wire's thermal time constant (thermal_tau_s > 0)")
        thermal = {"thermal_tau_s": float(thermal_tau_s), "alpha_W": [], "beta_W": [], "weights_mm": []}
        u = run_filters(calibration_params(dt_s, tau_s, i_sense_mA, slow_tau_s, thermal), train["v_V"],
                        train["i_mA"], train.get("segment"))[0][:, 4]
        plane = Preisach(float(np.nanpercentile(u, 0.1)), float(np.nanpercentile(u, 99.9)), int(hysteresis_intervals))
        hysteresis = {"thermal_tau_s": float(thermal_tau_s), "alpha_W": plane.alpha.tolist(),
                      "beta_W": plane.beta.tolist(), "weights_mm": [0.0] * plane.n_hysterons}
    p = calibration_params(dt_s, tau_s, i_sense_mA, slow_tau_s, hysteresis)
    xt, okt, _, states = run_filters(p, train["v_V"], train["i_mA"], train.get("segment"), fit_stride)
    rows = np.flatnonzero(okt[::fit_stride]) * fit_stride
    if okt.sum() < 100 or len(rows) < 100:
        raise ValueError("the monitor needs training and validation data above the sensing current")
    coef = _least_squares(np.c_[xt[rows, :4], states[rows // fit_stride]], np.asarray(train["d_mm"], float)[rows])
    if hysteresis:
        hysteresis["weights_mm"] = coef[5:].tolist()
    p = calibration_params(dt_s, tau_s, i_sense_mA, slow_tau_s, hysteresis)
    p[[M_LIN0, M_LINR, M_LINP, M_LINRS, M_LINPS]] = coef[:5]
    xv, okv, second_v, _ = run_filters(p, val["v_V"], val["i_mA"], val.get("segment"))
    if okv.sum() < 100:
        raise ValueError("the monitor needs training and validation data above the sensing current")
    residual_val = np.abs(np.asarray(val["d_mm"], float)[okv] - second_v[okv])
    tol_q = quantile if tolerance_quantile is None else tolerance_quantile
    out = {"linear": coef[:5].tolist(), "hysteresis": hysteresis,
           "linear_tolerance_mm": float(np.quantile(residual_val, tol_q)),
           "linear_val_rmse_mm": float(np.sqrt(np.mean(residual_val ** 2)))}
    Dt, Dv = np.asarray(train["d_mm"], float)[okt], np.asarray(val["d_mm"], float)[okv]
    for name, (t, v) in {"R_range_ohm": (xt[okt, 0], xv[okv, 0]), "P_range_W": (xt[okt, 1], xv[okv, 1]),
                         "d_range_mm": (Dt, Dv)}.items():
        lo, hi = float(t.min()), float(t.max())
        m = _margin(lo, hi, v, quantile)
        out[name] = [lo - m, hi + m]
    return out


# ---- the monitor as a detector --------------------------------------------------------------------------------

def detector_counts(estimate_mm: np.ndarray, true_mm: np.ndarray, flagged: np.ndarray,
                    threshold_mm: float = ERROR_THRESHOLD_MM) -> dict[str, int]:
    """Counts of one run: ticks, ticks with |estimate - true| > threshold (non-finite estimates count as
    wrong), those flagged (true positives) and flagged ticks whose estimate was fine (false alarms)."""
    est, true = np.asarray(estimate_mm, float), np.asarray(true_mm, float)
    wrong = ~(np.abs(est - true) <= threshold_mm)
    flagged = np.asarray(flagged, bool)
    return {"ticks": int(len(true)), "wrong_ticks": int(wrong.sum()), "detected_ticks": int((wrong & flagged).sum()),
            "false_alarm_ticks": int((flagged & ~wrong).sum())}


def detector_rates(counts: dict[str, int]) -> dict[str, float]:
    """Recall (NaN when no tick was wrong) and the false-alarm rate as a fraction of all ticks."""
    recall = counts["detected_ticks"] / counts["wrong_ticks"] if counts["wrong_ticks"] else float("nan")
    return {"monitor_recall": recall, "monitor_false_alarm_rate": counts["false_alarm_ticks"] / max(counts["ticks"], 1)}


def detector_summary(per_run: list[dict[str, int]]) -> dict:
    """Pooled over runs: the sums of the counts, then the rates."""
    total = {k: sum(c[k] for c in per_run) for k in ("ticks", "wrong_ticks", "detected_ticks", "false_alarm_ticks")}
    return {**total, **detector_rates(total), "runs": len(per_run)}
