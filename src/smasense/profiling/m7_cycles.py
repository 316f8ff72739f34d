"""Estimated Cortex-M7 cycles of an executed instruction stream: a documented cost model, as a low-high bracket.

Instructions / clock is only a lower bound on time: the M7 is a dual-issue in-order core, but FP results
have latency (a dependent FMA waits), VDIV.F32 takes ~14 cycles, loads and taken branches cost. ARM does not
publish the M7's instruction timings (unlike the M3/M4 TRMs), so the figures come from:

[LLVM]  LLVM's Cortex-M7 scheduling model, ``llvm/lib/Target/ARM/ARMScheduleM7.td`` (written by Arm):
        IssueWidth = 2, in order; one VFP pipe; FP add/sub/mul/moves latency 3; VFMA latency 6 with the
        accumulator read 3 cycles late (chained accumulations: 3); VDIV/VSQRT.F32 latency 16; load-use
        latency 1 for word loads (WriteLd) and VLDR.32 (M7LoadSP), 2 for byte/halfword loads (M7SlowLoad)
        and VLDR.64 (M7LoadDP); core<->FP moves latency 3; integer divide 7, single issue; load/store
        multiple single issue; mispredict penalty 4 (6 for forward branches).
[CM4]   Arm Cortex-M4 Technical Reference Manual (DDI 0439), Table 7-1, FPU instruction cycle counts:
        VDIV.F32 and VSQRT.F32 14 cycles (the same divider design; TI errata #776924 restates 14 cycles).
[QP]    M. Fisher, "Cortex-M7 instruction cycle counts, timings, and dual-issue combinations"
        (quinapalus.com/cm7cycles.html, measured on an STM32H730): which pairs dual issue; VFMA does not
        dual issue with VLDR (also Arm community forum thread 9930, "Cortex-M7 VFMA usage").

The model is a scoreboard over the executed instructions in program order: an instruction issues when
its source registers are ready and an issue slot is free; its result is ready ``latency`` cycles later.
Two parameter sets bound the cost:

- ``low``: dual issue of instructions that use different pipes (never two FP data-processing
  instructions, nor an FP data-processing instruction with an FP load/store [QP]); the best case of
  each cited latency: loads 1 (the word and VLDR.32 loads the generated C uses [LLVM]), the rest [LLVM];
  VDIV 14 cycles [CM4], not blocking independent work; taken branches predicted (no penalty).
- ``high``: single issue; latencies [LLVM], loads at their slowest (2) plus one cycle (a data cache or
  flash wait state); VDIV 16 cycles [LLVM] that also blocks the FP pipe; every taken branch mispredicted
  (6 cycles [LLVM]).

Both assume code and data in tightly coupled memory or cache (no cache misses; the profile's loops are
small and hot). It is an estimate, not a measurement: the bracket is the claim, not a point inside it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from smasense.errors import SmasenseError

SOURCES = {
    "LLVM": "LLVM ARMScheduleM7.td (Cortex-M7 scheduling model, by Arm)",
    "CM4": "Arm Cortex-M4 TRM DDI 0439, Table 7-1 (VDIV/VSQRT.F32 14 cycles)",
    "QP": "quinapalus.com/cm7cycles.html (measured M7 timings and dual-issue pairs)",
}


@dataclass(frozen=True)
class CostModel:
    name: str
    dual_issue: bool
    load_latency: int       # load-use cycles
    fp_latency: int         # FP add/sub/mul/compare/max/moves
    fma_latency: int        # VFMA result to a multiplicand
    fma_acc_latency: int    # VFMA result to the next VFMA's accumulator
    div_latency: int        # VDIV/VSQRT.F32
    div_blocks_fp: bool     # the divider holds the FP pipe until it is done
    core_fp_move_latency: int
    int_div_latency: int
    taken_branch_cycles: int
    multiple_cycles_per_register: float  # push/pop/ldm/stm/vpush/vpop


LOW = CostModel("low", dual_issue=True, load_latency=1, fp_latency=3, fma_latency=6, fma_acc_latency=3,
                div_latency=14, div_blocks_fp=False, core_fp_move_latency=3, int_div_latency=7,
                taken_branch_cycles=0, multiple_cycles_per_register=0.5)
HIGH = CostModel("high", dual_issue=False, load_latency=3, fp_latency=3, fma_latency=6, fma_acc_latency=6,
                 div_latency=16, div_blocks_fp=True, core_fp_move_latency=3, int_div_latency=12,
                 taken_branch_cycles=6, multiple_cycles_per_register=1.0)
MODELS = (LOW, HIGH)

_REG = re.compile(r"\b(r\d{1,2}|s\d{1,2}|d\d{1,2}|sp|lr|ip|fp|sl|sb)\b")
_RANGE = re.compile(r"\b([rsd])(\d{1,2})-[rsd](\d{1,2})\b")
_ALIASES = {"ip": "r12", "fp": "r11", "sl": "r10", "sb": "r9"}
_CONDITIONS = ("eq", "ne", "cs", "cc", "hs", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le")


def _registers(text: str) -> list[str]:
    """Registers named in an operand text, d registers as their two s halves, ranges expanded."""
    text = _RANGE.sub(lambda m: ", ".join(f"{m.group(1)}{k}" for k in range(int(m.group(2)), int(m.group(3)) + 1)),
                      text)
    out = []
    for reg in _REG.findall(text):
        reg = _ALIASES.get(reg, reg)
        if reg[0] == "d":
            out += [f"s{2 * int(reg[1:])}", f"s{2 * int(reg[1:]) + 1}"]
        else:
            out.append(reg)
    return out


@dataclass(frozen=True)
class Op:
    """One executed instruction, decoded for the cost model."""

    kind: str               # alu, mul, div, load, store, multiple, branch, fp, fma, fdiv, fload, fstore, fmove, vmrs
    dst: tuple[str, ...]
    src: tuple[str, ...]
    registers: int = 1      # transfers of a load/store multiple
    taken: bool = False     # a branch that changed the flow


def _base(mnemonic: str) -> str:
    m = mnemonic.split(".")[0]
    for c in _CONDITIONS:  # IT-block conditional forms (vldrle, movne, ...) and conditional branches
        if len(m) > len(c) and m.endswith(c) and m[:-len(c)] in ("b", "vldr", "vstr", "vmov", "mov", "ldr", "str",
                                                                 "add", "sub", "vadd", "vsub", "vmul", "vfma", "bx"):
            return m[:-len(c)]
    return m


def decode(mnemonic: str, operands: str, taken: bool = False) -> Op:
    """The cost-model view of one disassembled Thumb-2 / FPv5 instruction (objdump's spelling)."""
    base = _base(mnemonic)
    conditional = base != mnemonic.split(".")[0]
    regs = _registers(operands.split(";")[0].split("@")[0])
    flags = ("flags",) if conditional else ()
    if base in ("b", "bl", "bx", "blx", "cbz", "cbnz", "tbb", "tbh"):
        return Op("branch", (), (*regs, *(("flags",) if conditional else ())), taken=taken)
    if base == "it" or base.startswith("it"):
        return Op("alu", (), ("flags",))
    if base in ("push", "pop", "ldm", "ldmia", "stm", "stmia", "stmdb", "vpush", "vpop", "vldmia", "vstmia",
                "vldmdb", "vstmdb", "vldm", "vstm"):
        listed = _registers(operands[operands.find("{"):]) if "{" in operands else regs
        loads = base in ("pop", "ldm", "ldmia", "vpop", "vldmia", "vldmdb", "vldm")
        return Op("multiple", tuple(listed) if loads else (), () if loads else tuple(listed), registers=len(listed))
    if base == "vmrs":
        return Op("vmrs", ("flags",), ("fpflags",))
    if base in ("vcmp", "vcmpe"):
        return Op("fp", ("fpflags",), tuple(regs))
    if base in ("cmp", "cmn", "tst", "teq"):
        return Op("alu", ("flags",), tuple(regs))
    if base in ("vldr",):
        return Op("fload", tuple(regs[:1]) if regs and regs[0][0] == "s" else tuple(regs[:2]), tuple(regs[1:]) + flags)
    if base in ("vstr",):
        return Op("fstore", (), tuple(regs) + flags)
    if base.startswith("ldr"):
        return Op("load", tuple(regs[:1]), tuple(regs[1:]) + flags)
    if base.startswith("str"):
        return Op("store", (), tuple(regs) + flags)
    if base in ("vfma", "vfms", "vfnma", "vfnms", "vmla", "vmls", "vnmla", "vnmls"):
        return Op("fma", tuple(regs[:1]), tuple(regs))  # the destination is also the accumulator
    if base in ("vdiv", "vsqrt"):
        return Op("fdiv", tuple(regs[:1]), tuple(regs[1:]))
    if base == "vmov" and regs and any(r[0] == "r" for r in regs) and any(r[0] == "s" for r in regs):
        return Op("fmove", tuple(regs[:1]), tuple(regs[1:]))  # between core and FP registers
    if base.startswith("v"):
        return Op("fp", tuple(regs[:1]), tuple(regs[1:]) + flags)
    writes_flags = len(base) > 2 and base.endswith("s")  # adds, movs, lsls, ands, ...
    dst = tuple(regs[:1]) + (("flags",) if writes_flags else ())
    if base in ("sdiv", "udiv"):
        return Op("div", dst, tuple(regs[1:]))
    if base.startswith(("mul", "mla", "mls", "smul", "umul", "smla", "umla")):
        return Op("mul", dst, tuple(regs[1:]))
    return Op("alu", dst, tuple(regs[1:]) + flags)


_FP_PIPE = {"fp", "fma", "fdiv"}
_PIPE = {"alu": "alu", "mul": "mac", "div": "alu", "load": "load", "store": "store", "multiple": "lsm",
         "branch": "branch", "fp": "vfp", "fma": "vfp", "fdiv": "vfp", "fload": "vload", "fstore": "vstore",
         "fmove": "vmove", "vmrs": "vmove"}


def _latency(op: Op, model: CostModel) -> int:
    return {"alu": 1, "mul": 2, "div": model.int_div_latency, "load": model.load_latency,
            "multiple": model.load_latency, "fload": model.load_latency, "fp": model.fp_latency,
            "fma": model.fma_latency, "fdiv": model.div_latency, "fmove": model.core_fp_move_latency,
            "vmrs": 1}.get(op.kind, 0)


def _can_pair(first: Op, second: Op) -> bool:
    """Whether ``second`` may issue in the same cycle as ``first`` (low model)."""
    a, b = _PIPE[first.kind], _PIPE[second.kind]
    if "lsm" in (a, b) or "div" in (first.kind, second.kind) or "vmrs" in (first.kind, second.kind):
        return False  # load/store multiple, divides, flag transfers issue alone [LLVM]
    if a == b and a != "alu" and a != "load":
        return False  # one pipe each: FP, MAC, store, branch (two ALUs, two load ports)
    if {a, b} & {"vfp"} and {a, b} & {"vload", "vstore"}:
        return False  # VFMA/FP op with VLDR/VSTR does not dual issue [QP]
    return True


def estimate_cycles(ops: list[Op], model: CostModel) -> int:
    """Cycles to execute ``ops`` in order under ``model`` (scoreboard, in-order issue)."""
    ready: dict[str, float] = {}      # cycle at which each register's value can be read
    acc_ready: dict[str, float] = {}  # ... by the next FMA as its accumulator (forwarded late [LLVM])
    cycle, slot_free, last, fp_free, end = -1.0, False, None, 0.0, 0.0
    for op in ops:
        earliest = max([0.0, *(acc_ready.get(r, ready.get(r, 0.0)) if op.kind == "fma" and r == op.dst[0]
                               else ready.get(r, 0.0) for r in op.src)])
        if op.kind in _FP_PIPE:
            earliest = max(earliest, fp_free)
        if earliest <= cycle and slot_free and model.dual_issue and _can_pair(last, op):
            issue, slot_free = cycle, False           # the second instruction of a dual-issue pair
        else:
            issue, slot_free = max(earliest, cycle + 1.0), True
        cost = 1.0
        if op.kind == "multiple":
            cost = max(1.0, op.registers * model.multiple_cycles_per_register)
        if op.kind == "branch" and op.taken:
            cost += model.taken_branch_cycles
        if cost > 1.0:                                # nothing issues beside or during a multi-cycle issue
            cycle, slot_free = issue + cost - 1.0, False
        else:
            cycle = issue
        if op.kind == "fdiv" and model.div_blocks_fp:
            fp_free = issue + model.div_latency
        latency = _latency(op, model)
        for reg in op.dst:
            ready[reg] = issue + latency
            if op.kind == "fma":
                acc_ready[reg] = issue + model.fma_acc_latency
            else:
                acc_ready.pop(reg, None)
        last = op
        end = max(end, cycle + 1.0, *(ready[r] for r in op.dst))
    return int(round(end))


def cycle_bracket(ops: list[Op]) -> dict[str, int]:
    """``{"low": ..., "high": ...}`` estimated cycles of one executed instruction stream."""
    return {model.name: estimate_cycles(ops, model) for model in MODELS}


_LINE = re.compile(r"^\s*([0-9a-f]+):\s+(?:[0-9a-f]{4}\s?){1,2}\s+(\S+)\s*(.*)$")


def disassembly(objdump_text: str) -> dict[int, tuple[str, str]]:
    """``{address: (mnemonic, operands)}`` from ``arm-none-eabi-objdump -d`` output."""
    out = {}
    for line in objdump_text.splitlines():
        m = _LINE.match(line)
        if m and not m.group(2).startswith("."):  # .word literals are data
            out[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return out


class TraceError(SmasenseError):
    """An executed instruction stream the cost model cannot account for in full."""


def ops_from_trace(trace: list[tuple[int, int]], instructions: dict[int, tuple[str, str]]) -> list[Op]:
    """The executed ``(address, size)`` stream decoded; a branch is taken when the next address is not the
    one after it (the last instruction, the return, is taken). An executed address the disassembly does not
    hold is an error: costing it as anything (a 1-cycle nop) would make the bracket a guess."""
    ops = []
    for k, (address, size) in enumerate(trace):
        if address not in instructions:
            raise TraceError(f"executed instruction {k + 1} of {len(trace)} at address 0x{address:08x} is not in "
                             "the disassembled program (objdump -d): the cycle estimate cannot cost it")
        mnemonic, operands = instructions[address]
        taken = k + 1 == len(trace) or trace[k + 1][0] != address + size
        ops.append(decode(mnemonic, operands, taken))
    return ops


def trace_cycle_bracket(trace: list[tuple[int, int]], instructions: dict[int, tuple[str, str]],
                        executed: int) -> dict[str, int]:
    """The cycle bracket of an executed stream, checked to cover every one of the ``executed`` instructions
    the emulator counted (a trace that lost or gained instructions would bracket another program)."""
    ops = ops_from_trace(trace, instructions)
    if len(ops) != executed:
        raise TraceError(f"the cycle bracket covers {len(ops)} instructions, the emulator executed {executed}")
    return cycle_bracket(ops)
