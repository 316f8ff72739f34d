"""Executed instructions on an emulated Cortex-M7 (the STM32H743's core), per inference and per tick.

The C is built with ``arm-none-eabi-gcc -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb`` and
run in the ``unicorn`` emulator (``Uc(UC_ARCH_ARM, UC_MODE_THUMB)`` with ``UC_CPU_ARM_CORTEX_M7`` set
before mapping memory: ``UC_MODE_MCLASS`` would silently give an M33 without double-precision FPU).
A code hook counts (and records) every executed instruction between the call and its return; the
recorded stream gives an estimated cycle bracket (``m7_cycles``: a documented cost model with issue
slots, result latencies, dependency stalls, VDIV and branch costs). Instructions / 200 MHz alone is not
a time: dependent FP results stall, VDIV.F32 takes ~14 cycles.
"""

from __future__ import annotations

import re
import shutil
import struct
import sys
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from smasense.errors import SmasenseError
from smasense.profiling import m7_cycles
from smasense.profiling.embedded_estimate import CPU_HZ  # the seed's STM32H743 clock: one constant for both

ARM_GCC = "arm-none-eabi-gcc"
CPU_FLAGS = ("-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb")
OPT_FLAGS = ("-O2", "-ffunction-sections", "-fdata-sections")
FLASH, FLASH_SIZE = 0x08000000, 0x200000
RAM, RAM_SIZE = 0x20000000, 0x80000
STACK_TOP = RAM + RAM_SIZE
RETURN = FLASH + FLASH_SIZE - 0x100  # an address the code never reaches: emulation stops there

LINKER_SCRIPT = f"""MEMORY {{ FLASH (rx) : ORIGIN = {FLASH:#x}, LENGTH = {FLASH_SIZE // 1024}K
         RAM (rwx) : ORIGIN = {RAM:#x}, LENGTH = {RAM_SIZE // 1024}K }}
SECTIONS {{
  .text : {{ KEEP(*(.text.harness_*)) *(.text*) *(.rodata*) }} > FLASH
  .data : {{ *(.data*) }} > RAM
  .bss : {{ *(.bss*) *(COMMON) }} > RAM
  /DISCARD/ : {{ *(.ARM.exidx*) }}
}}
"""


def missing_parts() -> list[tuple[str, str]]:
    """What the Cortex-M7 profile lacks here, each with the one command that adds it: ``(what, command)``."""
    missing = []
    if shutil.which(ARM_GCC) is None:
        missing.append((f"{ARM_GCC} (with newlib)", TOOLCHAIN_INSTALL))
    try:
        import unicorn  # noqa: F401
    except ImportError:
        missing.append(("the unicorn package (a pinned dependency)", UNICORN_INSTALL))
    return missing


def toolchain_available() -> bool:
    return not missing_parts()


# The one command that adds the bare-metal toolchain with newlib (Debian/Ubuntu); unicorn is a pinned dependency.
TOOLCHAIN_INSTALL = "sudo apt-get install -y gcc-arm-none-eabi libnewlib-arm-none-eabi"
UNICORN_INSTALL = ".venv/bin/python -m pip install -e ."   # installs the pinned unicorn with the project


def missing_toolchain_message() -> str:
    missing = missing_parts() or [(f"{ARM_GCC} (with newlib)", TOOLCHAIN_INSTALL)]
    return ("Cortex-M7 profiling needs " + " and ".join(f"{what} ({command})" for what, command in missing)
            + "; .ci/run installs them")


def build_elf(sources: list[Path], include: Path, out: Path, entry_symbols: list[str]) -> dict:
    """Link ``sources`` for the M7; returns sizes (flash text+rodata, RAM data+bss) and max stack use."""
    out, include = out.resolve(), include.resolve()
    sources = [Path(p).resolve() for p in sources]
    out.parent.mkdir(parents=True, exist_ok=True)
    ld = out.with_suffix(".ld")
    ld.write_text(LINKER_SCRIPT)
    cmd = [ARM_GCC, *CPU_FLAGS, *OPT_FLAGS, "-std=c99", "-Wall", "-Wextra", "-Werror", "-fstack-usage",
           f"-I{include}", *map(str, sources), "-nostartfiles", "--specs=nano.specs", f"-T{ld}",
           "-Wl,--gc-sections", *(f"-Wl,--undefined={s}" for s in entry_symbols), "-o", str(out), "-lm", "-lc",
           "-lgcc"]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=out.parent)
    if result.returncode != 0:
        raise SmasenseError(f"Cortex-M7 build failed ({' '.join(cmd)}):\n{result.stderr}")
    size = subprocess.run(["arm-none-eabi-size", "-A", str(out)], capture_output=True, text=True, check=True).stdout
    sections = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\w+)\s+(\d+)", size, re.M)}
    stack = 0
    for su in out.parent.glob("*.su"):
        for line in su.read_text().splitlines():
            parts = line.split("\t")
            if len(parts) >= 2 and parts[1].strip().isdigit():
                stack = max(stack, int(parts[1]))
    return {"flash_bytes": sections.get(".text", 0), "ram_bytes": sections.get(".data", 0) + sections.get(".bss", 0),
            "max_stack_frame_bytes": stack}


def _symbols(elf: Path) -> dict[str, int]:
    out = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True).stdout
    return {parts[2]: int(parts[0], 16) for parts in (l.split() for l in out.splitlines()) if len(parts) == 3}


def _load_ihex(path: Path) -> list[tuple[int, bytes]]:
    """(address, bytes) chunks of an Intel HEX file (what objcopy writes for every loadable section)."""
    chunks, base = [], 0
    for line in path.read_text().splitlines():
        raw = bytes.fromhex(line[1:])
        addr, kind, data = int.from_bytes(raw[1:3], "big"), raw[3], raw[4:4 + raw[0]]  # raw[0]: byte count
        if kind == 0:
            chunks.append((base + addr, data))
        elif kind == 4:  # extended linear address: the upper 16 bits
            base = int.from_bytes(data, "big") << 16
    return chunks


def _f2u(x: float) -> int:
    return struct.unpack("<I", struct.pack("<f", x))[0]


def _u2f(u: int) -> float:
    return struct.unpack("<f", struct.pack("<I", u & 0xFFFFFFFF))[0]


@dataclass
class Emulator:
    """A Cortex-M7 with the ELF loaded; ``call`` runs one function and counts its instructions."""

    elf: Path

    def __post_init__(self):
        from unicorn import UC_ARCH_ARM, UC_HOOK_CODE, UC_MODE_THUMB, Uc
        from unicorn.arm_const import UC_CPU_ARM_CORTEX_M7

        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB)
        self.uc.ctl_set_cpu_model(UC_CPU_ARM_CORTEX_M7)  # before mapping memory
        self.uc.mem_map(FLASH, FLASH_SIZE)
        self.uc.mem_map(RAM, RAM_SIZE)
        hex_path = self.elf.with_suffix(".hex")
        subprocess.run(["arm-none-eabi-objcopy", "-O", "ihex", str(self.elf), str(hex_path)], check=True)
        for addr, data in _load_ihex(hex_path):
            self.uc.mem_write(addr, data)
        self.symbols = _symbols(self.elf)
        self.instructions = m7_cycles.disassembly(subprocess.run(["arm-none-eabi-objdump", "-d", str(self.elf)],
                                                                capture_output=True, text=True, check=True).stdout)
        self.count = 0
        self.trace: list[tuple[int, int]] = []  # (address, size) of every counted instruction of the last call
        self._hook_code = UC_HOOK_CODE

    def _on_code(self, uc, address, size, user_data):
        self.count += 1
        self.trace.append((address, size))

    def cycles(self) -> dict[str, int]:
        """The estimated cycle bracket of the last counted call (``m7_cycles``), covering all its instructions."""
        return m7_cycles.trace_cycle_bracket(self.trace, self.instructions, self.count)

    def call(self, name: str, r: tuple[int, ...] = (), s: tuple[float, ...] = (), count: bool = True) -> tuple[float, int, int]:
        """Call ``name`` (AAPCS hard-float: ints in r0.., floats in s0..); returns (s0, r0, instructions)."""
        from unicorn.arm_const import UC_ARM_REG_LR, UC_ARM_REG_R0, UC_ARM_REG_S0, UC_ARM_REG_SP

        if name not in self.symbols:
            raise SmasenseError(f"{self.elf}: no symbol {name}")
        for k, value in enumerate(r):
            self.uc.reg_write(UC_ARM_REG_R0 + k, value)
        for k, value in enumerate(s):
            self.uc.reg_write(UC_ARM_REG_S0 + k, _f2u(value))
        self.uc.reg_write(UC_ARM_REG_SP, STACK_TOP)
        self.uc.reg_write(UC_ARM_REG_LR, RETURN | 1)
        self.count, self.trace = 0, []
        # the per-instruction hook only while counting: an uncounted call (the stream's warm-up, ~10^7
        # instructions) then runs at the emulator's own speed instead of one Python call per instruction.
        # Unicorn instruments code when it translates it: the translated blocks are flushed whenever the hook
        # comes or goes, or blocks cached by an uncounted call would run uncounted.
        hook = None
        if count:
            hook = self.uc.hook_add(self._hook_code, self._on_code)
            self.uc.ctl_flush_tb()
        try:
            self.uc.emu_start(self.symbols[name] | 1, RETURN)
        finally:
            if hook is not None:
                self.uc.hook_del(hook)
                self.uc.ctl_flush_tb()
        return _u2f(self.uc.reg_read(UC_ARM_REG_S0)), self.uc.reg_read(UC_ARM_REG_R0), self.count

    def write_floats(self, address: int, values: np.ndarray) -> None:
        self.uc.mem_write(address, np.ascontiguousarray(values, dtype="<f4").tobytes())

    def read_floats(self, address: int, n: int) -> np.ndarray:
        return np.frombuffer(bytes(self.uc.mem_read(address, 4 * n)), dtype="<f4").copy()


SCRATCH = RAM + 0x40000  # inputs and outputs of harness calls, clear of .data/.bss and the stack


def profile_generated(c_dir: Path, prefix: str, window: np.ndarray, stream_v: np.ndarray, stream_i: np.ndarray,
                      work: Path) -> dict:
    """Instructions per inference and per streaming tick of our generated C, plus sizes and the results."""
    harness = work / f"harness_{prefix}.c"
    harness.write_text(f"""#include "{prefix}.h"
static {prefix}_stream_t harness_state;
float harness_net(const float *w) {{ return {prefix}_net((const float (*)[{prefix.upper()}_INPUTS])w); }}
void harness_init(void) {{ {prefix}_stream_init(&harness_state); }}
float harness_tick(float v, float i) {{ int ready; return {prefix}_stream_step(&harness_state, v, i, &ready); }}
""")
    elf = work / f"{prefix}.elf"
    sizes = build_elf([c_dir / f"{prefix}.c", harness], c_dir, elf, ["harness_net", "harness_init", "harness_tick"])
    emu = Emulator(elf)
    emu.write_floats(SCRATCH, window)
    y_net, _, n_net = emu.call("harness_net", r=(SCRATCH,))
    cycles_net = emu.cycles()
    emu.call("harness_init", count=False)
    for v, i in zip(stream_v[:-1], stream_i[:-1]):  # warm up to the steady state, uncounted
        emu.call("harness_tick", s=(float(v), float(i)), count=False)
    y_tick, _, n_tick = emu.call("harness_tick", s=(float(stream_v[-1]), float(stream_i[-1])))
    return {"instructions_per_inference": n_net, "instructions_per_tick": n_tick,
            "cycles_per_inference": cycles_net, "cycles_per_tick": emu.cycles(), "net_output_mm": y_net,
            "tick_output_mm": y_tick, **sizes}


def profile_emx(onnx_path: Path, window: np.ndarray, work: Path) -> dict:
    """The same ONNX model compiled by ``emx-onnx-cgen`` with the same flags: instructions per inference."""
    onnx_path, work = onnx_path.resolve(), work.resolve()
    exe = shutil.which("emx-onnx-cgen") or str(Path(sys.executable).with_name("emx-onnx-cgen"))  # the venv's
    c_file = work / "emx_model.c"
    cmd = [exe, "compile", "--input-dim", "batch=1", "--large-temp-threshold", "0", "--model-name", "emx_model",
           str(onnx_path), str(c_file)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise SmasenseError(f"emx-onnx-cgen failed: {result.stdout[-2000:]}{result.stderr[-2000:]}")
    source = c_file.read_text()
    fn = re.search(r"^void (\w+)\(const float window\[", source, re.M)
    if not fn:
        raise SmasenseError(f"{c_file}: cannot find the generated entry function")
    harness = work / "harness_emx.c"
    w, f = window.shape[-2:]
    harness.write_text(f"""void {fn.group(1)}(const float window[1][{w}][{f}], float d_mm[1]);
float harness_emx(const float *w) {{ float y[1]; {fn.group(1)}((const float (*)[{w}][{f}])w, y); return y[0]; }}
""")
    elf = work / "emx_model.elf"
    # emx's own C is not written for -Werror -Wextra: build it with the same CPU and optimization flags only
    cmd = [ARM_GCC, *CPU_FLAGS, *OPT_FLAGS, "-std=c99", f"-I{work}", str(c_file), str(harness), "-nostartfiles",
           "--specs=nano.specs", f"-T{elf.with_suffix('.ld')}", "-Wl,--gc-sections", "-Wl,--undefined=harness_emx",
           "-o", str(elf), "-lm", "-lc", "-lgcc"]
    elf.with_suffix(".ld").write_text(LINKER_SCRIPT)
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
    if result.returncode != 0:
        raise SmasenseError(f"emx-onnx-cgen C build failed:\n{result.stderr[-3000:]}")
    emu = Emulator(elf)
    emu.write_floats(SCRATCH, window)
    y, _, n = emu.call("harness_emx", r=(SCRATCH,))
    cycles = emu.cycles()
    size = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], capture_output=True, text=True, check=True).stdout
    text = re.search(r"^\.text\s+(\d+)", size, re.M)
    return {"instructions_per_inference": n, "cycles_per_inference": cycles, "net_output_mm": y, "flash_bytes": int(text.group(1)) if text else None}
