"""The Cortex-M7 cycle cost model, the rational sigmoid's accuracy, Table 1's embedded column, JIT-free timing."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from smasense.export.c_build import compile_shared
from smasense.export.c_codegen import RATIONAL_SIGMOID_CLAMP, SIGMOIDS, _prelude
from smasense.nets.table1 import embedded_column, markdown
from smasense.util.timing import JitExcludingTimer
from smasense.profiling.m7_cycles import (HIGH, LOW, TraceError, cycle_bracket, decode, disassembly, estimate_cycles,
                                         trace_cycle_bracket)


def ops(*lines: str):
    return [decode(*line.split(" ", 1)) for line in lines]


def test_dependent_fp_results_stall_and_independent_ones_do_not():
    chain = ops("vmul.f32 s0, s1, s2", "vmul.f32 s3, s0, s0", "vmul.f32 s4, s3, s3", "vmul.f32 s5, s4, s4")
    independent = ops("vmul.f32 s0, s1, s2", "vmul.f32 s3, s1, s1", "vmul.f32 s4, s2, s2", "vmul.f32 s5, s6, s6")
    for model in (LOW, HIGH):
        assert estimate_cycles(chain, model) >= 4 * model.fp_latency  # each waits for the last result
        assert estimate_cycles(independent, model) <= 4 + model.fp_latency  # one FP pipe, pipelined


def test_a_division_costs_its_latency_and_a_load_pairs_with_an_integer_op_only_in_the_low_model():
    division = ops("vdiv.f32 s0, s1, s2", "vadd.f32 s3, s0, s4")
    assert estimate_cycles(division, LOW) >= 14 + 3 and estimate_cycles(division, HIGH) >= 16 + 3
    pair = ops("vldr s1, [r0, #4]", "adds r1, #1")
    assert estimate_cycles(pair, LOW) < estimate_cycles(pair, HIGH)
    loads_and_fmas = ops(*[line for k in range(8) for line in ("vldr s3, [r0, #4]", f"vfma.f32 s{8 + k}, s3, s2")])
    assert estimate_cycles(loads_and_fmas, LOW) >= 16  # never paired on the M7: a MAC costs two cycles


def test_a_division_holds_the_fp_pipe_in_the_high_model_only():
    """The high model's divider blocks the FP pipe until it is done: an independent VADD behind a VDIV waits for
    it there, and issues at once in the low model."""
    behind = ops("vdiv.f32 s0, s1, s2", "vadd.f32 s3, s4, s5")
    assert estimate_cycles(behind, HIGH) >= HIGH.div_latency + HIGH.fp_latency
    assert estimate_cycles(behind, LOW) <= LOW.div_latency + 1


def test_the_low_model_takes_the_best_case_load_latency_of_its_source():
    """[LLVM] ARMScheduleM7.td: word loads (WriteLd) and VLDR.32 (M7LoadSP) have load-use latency 1; the low
    bound is that best case (a dependent op issues the next cycle), the high one pays more."""
    word = ops("ldr r1, [r0, #4]", "adds r2, r1, #1")
    single = ops("vldr s1, [r0, #4]", "vadd.f32 s2, s1, s1")
    assert estimate_cycles(word, LOW) == 1 + 1
    assert estimate_cycles(single, LOW) == 1 + LOW.fp_latency
    assert estimate_cycles(word, HIGH) > estimate_cycles(word, LOW)


def test_an_fma_chain_on_the_accumulator_is_faster_than_through_a_multiplicand():
    accumulate = ops(*["vfma.f32 s0, s1, s2"] * 4)
    through_product = ops("vfma.f32 s0, s1, s2", "vfma.f32 s3, s0, s2", "vfma.f32 s4, s3, s2", "vfma.f32 s5, s4, s2")
    assert estimate_cycles(accumulate, LOW) < estimate_cycles(through_product, LOW)


def test_taken_branches_cost_in_the_high_model():
    taken = [decode("b.n", "8000 <x>", taken=True)] * 3
    assert estimate_cycles(taken, HIGH) >= 3 * (1 + HIGH.taken_branch_cycles)
    bracket = cycle_bracket(taken)
    assert bracket["low"] <= bracket["high"]


PROGRAM = disassembly("""
08000100 <f>:
 8000100:	ee20 0a01 	vmul.f32	s0, s0, s2
 8000104:	3101      	adds	r1, #1
 8000106:	4770      	bx	lr
""")


def test_a_trace_is_costed_only_where_the_disassembly_holds_every_executed_instruction():
    trace = [(0x8000100, 4), (0x8000104, 2), (0x8000106, 2)]
    assert trace_cycle_bracket(trace, PROGRAM, executed=3)["high"] >= 3
    stray = [(0x8000100, 4), (0x8000200, 2), (0x8000106, 2)]  # an address outside the program
    with pytest.raises(TraceError, match="instruction 2 of 3 at address 0x08000200 is not in the disassembled"):
        trace_cycle_bracket(stray, PROGRAM, executed=3)


def test_a_bracket_must_cover_as_many_instructions_as_were_executed():
    with pytest.raises(TraceError, match="covers 2 instructions, the emulator executed 3"):
        trace_cycle_bracket([(0x8000100, 4), (0x8000106, 2)], PROGRAM, executed=3)


def test_the_rational_sigmoid_is_within_3e7_of_the_exact_one_and_safe_everywhere(tmp_path):
    source = tmp_path / "sigmoid.c"
    source.write_text('#define SMA_FMA(a, b, c) ((a) * (b) + (c))\n' + _prelude("rational") +
                      "void sigmoid_batch(const float *x, int n, float *y) "
                      "{ for (int k = 0; k < n; ++k) y[k] = sma_sigmoid(x[k]); }\n")
    lib = ctypes.CDLL(str(compile_shared(source, tmp_path / "sigmoid.so")))
    f32p = np.ctypeslib.ndpointer(np.float32, flags="C_CONTIGUOUS")
    lib.sigmoid_batch.argtypes = [f32p, ctypes.c_int, f32p]

    def sigmoid(x):
        x = np.ascontiguousarray(x, np.float32)
        y = np.empty_like(x)
        lib.sigmoid_batch(x, len(x), y)
        offset, scale = SIGMOIDS["rational"][1]  # the C returns g, sigmoid = offset + scale g
        return (offset + scale * y.astype(np.float64)).astype(np.float32)

    x = np.linspace(-40, 40, 2_000_001, dtype=np.float32)
    exact = 1 / (1 + np.exp(-x.astype(np.float64)))
    assert np.max(np.abs(sigmoid(x) - exact)) <= 3e-7
    edge = sigmoid(np.array([np.nan, np.inf, -np.inf, 1e30, -1e30], np.float32))
    assert np.all(np.isfinite(edge)) and edge[1] == pytest.approx(1, abs=2e-7) and edge[2] == pytest.approx(0, abs=2e-7)
    assert edge[0] == sigmoid(np.array([-RATIONAL_SIGMOID_CLAMP], np.float32))[0]  # NaN -> the clamp


def test_table1_embedded_column_shows_the_cycle_bracket_beside_the_instructions():
    profile = {"models": {"type1/nn10": {"smasense": {"instructions_per_inference": 9529,
                                                      "time_ms_at_200MHz": {"low": 0.0771, "high": 0.105}}}}}
    cell = embedded_column("type1", "nn10", {"metrics": {"embedded_estimate_ms": 1.0}}, profile)
    assert (cell["embedded_ms_low"], cell["embedded_ms_high"], cell["m7_instructions"]) == (0.0771, 0.105, 9529)
    row = {"name": "nn10", "inputs": ["R_ohm", "P_W"], "h1": "16 (recurrent)", "h2": "8 (simple)", "parameters": 1,
           "macs": 1, "torch_latency_us": 1.0, "onnxruntime_latency_us": 1.0, "train_rmse_mm": 0.1,
           "val_rmse_mm": 0.1, "val_rmse_pct_of_max": 1.0, "paper_row": None, "paper_execution_ms": None,
           "epochs": 30, "stopped_by": "early_stopping",
           "baselines_rmse_mm": {"constant": {"train": 1.0, "val": 1.0}, "linear": {"train": 0.5, "val": 0.5}},
           "verdict": {"vs_linear": 0.2, "passed": True, "min_improvement": 0.2, "judged_on": "val"}, **cell}
    text = markdown([row], "type1", [], "smoke")
    assert "0.0771-0.1050 (9529 instr.)" in text and "estimated cycles" in text


def test_the_timer_reports_jit_compilation_apart():
    from numba import njit

    @njit(cache=False)
    def fresh(n):  # a new function: its first call compiles
        total = 0.0
        for k in range(n):
            total += k * 0.5
        return total

    first = JitExcludingTimer().start()
    fresh(10)
    first.stop()
    second = JitExcludingTimer().start()
    fresh(10)
    second.stop()
    assert first.jit_s > 0.0 and first.run_s < 0.5 * first.wall_s  # compiling dominated the first call
    assert second.jit_s == 0.0 and second.run_s == pytest.approx(second.wall_s)
