"""The closed loop: the simulated rig stepped at 1 kHz with the same kernel as `simulate`.

Each tick the rig applies the current chosen at the previous tick and its ADCs sample v, i and the laser;
the controller sees either the laser reading (sensor-based) or the self-sensing estimate that the exported
C streaming API computes from the measured v and i (what runs on the microcontroller). Errors are always
scored against the simulator's true displacement.
"""

from __future__ import annotations

import numpy as np

from smasense.control.controllers import PIFeedforward
from smasense.control.monitor import PlausibilityMonitor
from smasense.export.c_build import HostModel
from smasense.rig import physics as ph
from smasense.rig.model import SimulatedRig


def run_closed_loop(rig: SimulatedRig, controller, target_mm: np.ndarray, feedback: str,
                    estimator: HostModel | None = None, monitor: PlausibilityMonitor | None = None,
                    card: dict | None = None, warmup_s: float = 2.0, warmup_current_mA: float = 0.0,
                    disturbance: tuple[int, int, float] | None = None, compiled: bool = True,
                    record_adc: bool = False) -> dict:
    """Run one scenario; returns per-tick arrays (after the warm-up) and the monitor's flag count.

    ``card`` is the run card of the rig (its calibration turns ADC counts into V, mA, mm). During the
    warm-up the rig carries ``warmup_current_mA`` so the estimator's window fills (1 s of history).
    ``disturbance = (tick, parameter index, value)`` changes one rig parameter at that tick (e.g. a load
    step on the bias-spring preload ``physics.P_FPRE``). With ``compiled`` (the default), the paper's
    PI + feedforward with the C estimator runs in the compiled loop of ``fast_loop`` (identical results).
    With ``record_adc`` the raw ADC counts of every tick, warm-up included, come back too (``v_adc``, ``i_adc``,
    ``laser_adc``: a raw rig log of the run, as the aggregation stage writes).
    """
    if feedback not in ("laser", "self_sensing"):
        raise ValueError(f"feedback must be 'laser' or 'self_sensing', got {feedback!r}")
    if feedback == "self_sensing" and estimator is None:
        raise ValueError("self-sensing feedback needs an estimator (the exported C streaming model)")
    cal, adc = card["calibration"], card["adc"]
    volts_per_count = adc["reference_V"] / ((1 << int(adc["bits"])) - 1)
    # the run card's linear calibration as (gain per count, offset) scalars: this loop runs 1000 times a second
    (gv, ov), (gi, oi), (gl, ol) = ((cal[ch]["gain_per_V"] * volts_per_count, cal[ch]["offset"])
                                    for ch in ("v", "i", "laser"))

    dt = rig.dt_s
    n_warm = int(warmup_s / dt)
    n = len(target_mm)
    if estimator is not None:
        estimator.reset()
    controller.reset()
    if monitor:
        monitor.reset()
    if compiled and not record_adc and isinstance(controller, PIFeedforward) and isinstance(estimator, HostModel):
        from smasense.control.fast_loop import run_pi_compiled

        out = run_pi_compiled(rig, controller, target_mm, feedback, estimator, monitor, (gv, ov, gi, oi, gl, ol),
                              n_warm, warmup_current_mA, disturbance)
        out["monitor_checks"] = monitor.check_counts() if monitor else {}
        return out
    out = {k: np.empty(n) for k in ("target_mm", "true_mm", "laser_mm", "estimate_mm", "current_mA", "T_C")}
    out["fallback"] = np.zeros(n, dtype=bool)
    adc = np.empty((n_warm + n, 3), dtype=np.int64) if record_adc else None
    i_cmd = warmup_current_mA
    for k in range(n_warm + n):
        row = rig.step(i_cmd)
        v = gv * row[ph.O_VADC] + ov
        i = gi * row[ph.O_IADC] + oi
        laser = gl * row[ph.O_LADC] + ol
        if adc is not None:
            adc[k] = row[ph.O_VADC], row[ph.O_IADC], row[ph.O_LADC]
        est = estimator.step(v, i)[0] if estimator is not None else np.nan
        if k < n_warm:
            continue
        j = k - n_warm
        if disturbance is not None and j == disturbance[0]:
            rig.params[disturbance[1]] = disturbance[2]
        target_next = target_mm[min(j + 1, n - 1)]
        if feedback == "laser":
            i_cmd = controller.step(target_next, laser)
        elif monitor is None:
            i_cmd = controller.step(target_next, est)
        else:  # the monitor judges the estimate first: an untrusted one is not what the controller sees
            trusted = monitor.check(est, v, i)
            i_cmd = monitor.command_mA(controller.step(target_next, monitor.feedback_mm(est, trusted)),
                                       target_next, trusted)
            out["fallback"][j] = not trusted
        out["target_mm"][j] = target_mm[j]
        out["true_mm"][j] = row[ph.O_D_MM]
        out["laser_mm"][j] = laser
        out["estimate_mm"][j] = est
        out["current_mA"][j] = row[ph.O_I_MA]
        out["T_C"][j] = row[ph.O_T_C]
    out["monitor_flags"] = monitor.flags if monitor else 0
    out["monitor_checks"] = monitor.check_counts() if monitor else {}
    if adc is not None:
        out["v_adc"], out["i_adc"], out["laser_adc"] = adc.T.copy()
    return out
