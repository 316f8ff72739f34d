"""A MAC-based estimate of the execution time on the STM32H743 (Cortex-M7 at 200 MHz).

An ESTIMATE, not a measurement: it fills the embedded-time column until the emulated Cortex-M7 profiler
(export stage) counts executed instructions. Cycle costs: a float multiply-accumulate with its two
loads ~4 cycles on the M7's single-precision FPU, ``expf`` for a sigmoid ~60 cycles, a ReLU ~2 cycles.
"""

from __future__ import annotations

CPU_HZ = 200e6  # the seed's STM32H743 at 200 MHz (section 2.3); cortex_m7 reads it from here
CYCLES_PER_MAC = 4.0
CYCLES_PER_SIGMOID = 60.0
CYCLES_PER_RELU = 2.0


def estimated_cycles(cost: dict) -> float:
    return cost["macs"] * CYCLES_PER_MAC + cost["sigmoids"] * CYCLES_PER_SIGMOID + cost["relus"] * CYCLES_PER_RELU


def estimated_time_ms(cost: dict) -> float:
    return estimated_cycles(cost) / CPU_HZ * 1e3
