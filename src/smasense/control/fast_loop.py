"""A compiled closed loop for the paper's PI + feedforward controller: rig kernel, exported C estimator and
controller in one numba function, so a tick costs a few microseconds instead of Python's ~15.

It is a specialization of :func:`smasense.control.runner.run_closed_loop` for ``PIFeedforward`` with the C
streaming estimator, with the same tick order, the same arithmetic and the same noise stream; the runner
dispatches to it, and ``tests/control`` checks that both give bit-identical traces.
"""

from __future__ import annotations

import ctypes
import hashlib
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from smasense.control import monitor as _monitor
from smasense.control.monitor import (FALLBACK_NONE, FALLBACK_SECOND, FALLBACKS, S_FLAGS, linear_estimate,
                                      monitor_tick)
from smasense.rig import physics as ph


@intrinsic
def _stream_step(typingctx, step_address, state_address, v, i, ready_address):
    """``stream_step(state, (float) v, (float) i, ready)`` of the C estimator at ``step_address``: the
    ``HostModel.raw_step`` call, as a ctypes function gave it (float32 arguments and result), through a
    function pointer that is an argument. Why: with the ctypes function itself a compile-time constant, every
    loaded library (every process, every build) compiled the loop anew (1.3 s each) and nothing could be
    cached; with the address an argument the loop is compiled once and cached (``cache=True``)."""
    if not all(isinstance(a, types.Integer) for a in (step_address, state_address, ready_address)):
        return None
    if not all(isinstance(a, (types.Float, types.Integer)) for a in (v, i)):
        return None
    sig = types.float32(step_address, state_address, v, i, ready_address)

    def codegen(context, builder, signature, args):
        void_p = ir.IntType(8).as_pointer()
        f32 = ir.FloatType()
        fn_type = ir.FunctionType(f32, [void_p, f32, f32, void_p])
        fn = builder.inttoptr(args[0], fn_type.as_pointer())
        state = builder.inttoptr(args[1], void_p)
        ready = builder.inttoptr(args[4], void_p)
        v32 = context.cast(builder, args[2], signature.args[2], types.float32)
        i32 = context.cast(builder, args[3], signature.args[3], types.float32)
        return builder.call(fn, [state, v32, i32, ready])

    return sig, codegen


@njit(cache=True)
def _loop(step_address, state, x, z, w, p, noise, target, n_warm, warm_current, cal, ff, gains, use_monitor,
          mon_mode, mon_params, mon_state, fallback_ff, fallback_bounds, use_laser, est_state, ready_ptr, dist_tick,
          dist_index, dist_value, out):
    kp, ki, ka, i_min, i_max, dt = gains[0], gains[1], gains[2], gains[3], gains[4], gains[5]
    gv, ov, gi, oi, gl, ol = cal[0], cal[1], cal[2], cal[3], cal[4], cal[5]
    integral = 0.0
    cmd = np.empty(1)
    row = np.empty((1, ph.N_OUT))
    i_cmd = warm_current
    n = target.shape[0]
    for k in range(n_warm + n):
        cmd[0] = i_cmd
        ph.advance(state, x, z, w, p, cmd, noise[k:k + 1], row)
        v = gv * row[0, ph.O_VADC] + ov
        i = gi * row[0, ph.O_IADC] + oi
        laser = gl * row[0, ph.O_LADC] + ol
        est = _stream_step(step_address, est_state, v, i, ready_ptr)
        if k < n_warm:
            continue
        j = k - n_warm
        if j == dist_tick:
            p[dist_index] = dist_value
        fb = laser if use_laser else est
        t_next = target[min(j + 1, n - 1)]
        trusted, second = True, np.nan
        if not use_laser and use_monitor:  # as the runner: PlausibilityMonitor.feedback_mm, command_mA
            trusted = monitor_tick(mon_params, mon_state, est, v, i)[1]
            second = linear_estimate(mon_params, mon_state)
            if not trusted and mon_mode == FALLBACK_SECOND and np.isfinite(second):
                fb = second
        e = t_next - fb
        i_ff = 0.0
        for c in ff:
            i_ff = i_ff * t_next + c
        u = kp * e + integral + i_ff
        i_cmd = min(max(u, i_min), i_max)
        integral += dt * (ki * e - ka * (u - i_cmd))
        if not trusted and mon_mode != FALLBACK_NONE:
            if mon_mode == FALLBACK_SECOND and np.isfinite(second):
                i_cmd = min(i_cmd, fallback_bounds[1])
            else:  # as PlausibilityMonitor.fallback_current_mA
                i_fb = 0.0 if fallback_ff.shape[0] else fallback_bounds[0]
                for c in fallback_ff:
                    i_fb = i_fb * t_next + c
                i_cmd = min(max(i_fb, fallback_bounds[0]), fallback_bounds[1])
        out[j, 0] = target[j]
        out[j, 1] = row[0, ph.O_D_MM]
        out[j, 2] = laser
        out[j, 3] = est
        out[j, 4] = row[0, ph.O_I_MA]
        out[j, 5] = row[0, ph.O_T_C]
        out[j, 6] = 0.0 if trusted else 1.0
    return integral


def _dependency_digest() -> str:
    """sha256 of the sources whose kernels ``_loop`` compiles into itself (the rig's physics, the monitor)."""
    return hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in (ph, _monitor))).hexdigest()


def _key_cache_on_dependencies(dispatcher) -> bool:
    """Make the on-disk cache of ``dispatcher`` go stale when physics.py or monitor.py changes; True where it could.

    numba keys a cached function's index on its own file only (mtime and size of this file): a change to
    physics.py or monitor.py would leave the cached loop with the old kernels compiled in. The index's stamp
    (``_source_stamp``, numba internals of the pinned version) also gets their digest, so such a change makes
    numba compile the loop again. Where a numba version lacks that attribute, the loop is not cached at all
    (compiled once per process: slower to start, never stale) rather than cached on the wrong key."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    if cache_file is None or not hasattr(cache_file, "_source_stamp"):
        from numba.core.caching import NullCache
        dispatcher._cache = NullCache()
        return False
    cache_file._source_stamp = (cache_file._source_stamp, _dependency_digest())
    return True


LOOP_CACHED = _key_cache_on_dependencies(_loop)


def run_pi_compiled(rig, controller, target_mm: np.ndarray, feedback: str, estimator, monitor, cal: tuple,
                    n_warm: int, warmup_current_mA: float, disturbance) -> dict:
    """The compiled path of the runner (same inputs, same outputs)."""
    n = len(target_mm)
    gains = np.array([controller.kp, controller.ki, controller.ka, controller.i_min_mA, controller.i_max_mA,
                      controller.dt_s])
    mon_params = monitor.params if monitor is not None else np.zeros(0)
    mon_state = monitor.state if monitor is not None else np.zeros(0)
    fallback_ff = np.asarray(monitor.fallback_feedforward if monitor is not None else (), float)
    bounds = np.array([monitor.fallback_mA, monitor.fallback_max_mA] if monitor is not None else [0.0, 0.0])
    noise = rig.noise.take(n_warm + n)
    out = np.empty((n, 7))
    dist = disturbance if disturbance is not None else (-1, 0, 0.0)
    step_address = ctypes.cast(estimator.raw_step, ctypes.c_void_p).value
    integral = _loop(step_address, rig.state, rig.x, rig.z, rig.w, rig.params, noise,
                     np.ascontiguousarray(target_mm, float), n_warm, float(warmup_current_mA), np.asarray(cal, float),
                     np.asarray(controller._ff, float), gains, monitor is not None,
                     FALLBACKS.index(monitor.fallback) if monitor is not None else 0, mon_params, mon_state,
                     fallback_ff, bounds, feedback == "laser", estimator.state_address,
                     estimator.ready_address, int(dist[0]), int(dist[1]), float(dist[2]), out)
    controller.integral = integral
    flags = int(monitor.state[S_FLAGS]) if monitor is not None else 0
    if monitor is not None:
        monitor.flags = flags
    names = ("target_mm", "true_mm", "laser_mm", "estimate_mm", "current_mA", "T_C")
    result = {name: out[:, k].copy() for k, name in enumerate(names)}
    result["fallback"] = out[:, 6] > 0.5
    result["monitor_flags"] = int(flags)
    return result
