"""Export of the shared multi-wire model with one wire's constants, with the parity checks of NN10's export.

Into ``out_dir``:

- ``model.onnx``: inputs ``window`` (physical units, as NN10's) and ``wire`` (the per-wire constants, in
  :data:`WIRE_VECTOR` order), output ``d_mm``: one ONNX file for every wire;
- ``c/sma_shared.{c,h}``: the network and streaming API with a ``sma_shared_wire_t`` argument (the same
  sources for every wire), and ``c/sma_shared_wire_<wire>.c``: this wire's constants;
- ``c/sma_shared_wire_set.{c,h}`` (the same for every wire) and ``c/sma_shared_calibration_<wire>.c``: the
  wire's calibration without its physical constants, and ``sma_shared_wire_set(&wire, &calibration, R_cold_ohm,
  P_scale_W, D_scale_mm)``, which fills the ``sma_shared_wire_t`` at run time: firmware reads the cold
  resistance at power-up and needs only that reading and the run card's P_scale and D_scale (zero-shot: the
  identity calibration of any wire);
- ``calibrated.json``: the constants (physical and calibration), the parity figures and checks.

Parity as NN10: onnxruntime vs torch <= 1e-5 mm, C network vs onnxruntime <= 1e-4 mm, C streaming vs the
Python pipeline <= 1e-3 mm on the wire's raw test log, no NaN or Inf after bad inputs.
"""

from __future__ import annotations

import ctypes
import json
import logging
import math
import tempfile
import warnings
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf
from torch import nn

from smasense.errors import SmasenseError
from smasense.export.c_build import HostModel, compile_shared
from smasense.export.c_codegen import _floats, generate_c, h1_bias_folded, output_folded
from smasense.export.onnx_export import onnx_session
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FeatureSettings
from smasense.features.wire_normalization import WireConstants
from smasense.util.io import atomic_write_bytes
from smasense.nets.architectures import SelfSensingNet
from smasense.nets.shared import Calibration, PhysicalCalibratedNet, calibrated_forward, output_layer

PREFIX = "sma_shared"
# The ONNX ``wire`` input: the physical constants, then the calibration (its parameters in order).
WIRE_VECTOR = ("R_cold_ohm", "P_scale_W", "D_scale_mm", "input_gain", "input_offset", "h1_bias",
               "output_weight", "output_gain", "output_offset")


def wire_vector(constants: WireConstants, calib: Calibration) -> np.ndarray:
    c = calib.to_dict()
    return np.concatenate([[constants.R_cold_ohm, constants.P_scale_W, constants.D_scale_mm],
                           *(np.ravel(c[k]) for k in WIRE_VECTOR[3:])]).astype(np.float32)


class WireInputNet(nn.Module):
    """``(window, wire) -> d_mm``: the shared network with the wire's constants as a graph input."""

    def __init__(self, net: SelfSensingNet, norm: Normalization):
        super().__init__()
        self.net = net
        self.F, self.H1, self.L = net.spec.n_inputs, net.spec.h1_units, net.spec.last_hidden_units
        self.register_buffer("mean", torch.tensor(norm.mean, dtype=torch.float32))
        self.register_buffer("std", torch.tensor(norm.std, dtype=torch.float32))

    def forward(self, window: torch.Tensor, wire: torch.Tensor) -> torch.Tensor:
        scale, D_scale = wire[0:2], wire[2]
        calib = _CalibrationView(*torch.split(wire[3:], [self.F, self.F, self.H1, self.L, 1, 1]))
        return calibrated_forward(self.net, calib, (window / scale - self.mean) / self.std) * D_scale


class _CalibrationView:
    """A :class:`Calibration`'s fields as tensors sliced from the ``wire`` input."""

    def __init__(self, input_gain, input_offset, h1_bias, output_weight, output_gain, output_offset):
        self.input_gain, self.input_offset, self.h1_bias = input_gain, input_offset, h1_bias
        self.output_weight, self.output_gain, self.output_offset = output_weight, output_gain[0], output_offset[0]


def c_wire_calibration(net: SelfSensingNet, norm: Normalization, calib: Calibration) -> np.ndarray:
    """The ``sma_shared_calibration_t`` fields (all floats, in order): the wire's constants without its
    physical ones, i.e. :func:`c_wire_constants` at R_cold = P_scale = D_scale = 1.

    The C network sees u = gain * filtered + offset with the standardization folded into H1; matching
    (u - mean) / std = g (s / K - mean) / std + c gives gain = g / K and offset = mean (1 - g) + std c; the
    output neuron is the calibrated one (:func:`output_layer`), as the C stores it, per unit of D_scale (the
    fold is linear in it)."""
    mean, std = np.asarray(norm.mean, np.float64), np.asarray(norm.std, np.float64)
    c = {k: np.asarray(v, np.float64) for k, v in calib.to_dict().items()}
    offset = mean * (1.0 - c["input_gain"]) + std * c["input_offset"]
    h1_bias = h1_bias_folded(net, mean, std) + c["h1_bias"]
    out_W, out_b = output_folded(net, *output_layer(net, calib))
    return np.concatenate([c["input_gain"], offset, h1_bias, out_W, [out_b]])


def wire_fields(calibration: np.ndarray, constants: WireConstants, n_inputs: int, last_units: int) -> np.ndarray:
    """``sma_shared_wire_t`` from a calibration (:func:`c_wire_calibration`) and the physical constants: what
    ``sma_shared_wire_set`` computes in C. The inputs are R and P, in that order: gain / (R_cold, P_scale);
    the output neuron (its ``last_units`` weights and bias, the last fields) times D_scale."""
    if n_inputs != 2:
        raise SmasenseError(f"{PREFIX}: the physical constants scale the inputs R and P, got {n_inputs} inputs")
    out = np.array(calibration, np.float64)
    out[:n_inputs] /= np.array([constants.R_cold_ohm, constants.P_scale_W])
    out[-(last_units + 1):] *= constants.D_scale_mm
    return out


def c_wire_constants(net: SelfSensingNet, norm: Normalization, constants: WireConstants,
                     calib: Calibration) -> np.ndarray:
    """The ``sma_shared_wire_t`` fields (all floats, in order) for one wire (:func:`c_wire_calibration`
    with its physical constants, :func:`wire_fields`)."""
    return wire_fields(c_wire_calibration(net, norm, calib), constants, net.spec.n_inputs,
                       net.spec.last_hidden_units).astype(np.float32)


def _struct_body(fields: np.ndarray, n_inputs: int, h1_units: int) -> str:
    """The four array initializers (input gain, input offset, H1 bias, output weights) of a wire or calibration
    struct; the scalar last field follows them."""
    F, H1 = n_inputs, h1_units
    parts = [fields[:F], fields[F:2 * F], fields[2 * F:2 * F + H1], fields[2 * F + H1:-1]]
    return ",\n    ".join("{ " + _floats(p).replace("\n    ", "\n      ") + " }" for p in parts)


def c_wire_source(wire: str, fields: np.ndarray, constants: WireConstants, n_inputs: int, h1_units: int) -> str:
    """``const sma_shared_wire_t sma_shared_wire_<wire>``, the fields of :func:`c_wire_constants`."""
    body = _struct_body(fields, n_inputs, h1_units)
    return (f"/* {wire}: constants of the shared model's streaming API (generated by smasense).\n"
            f" * R_cold = {constants.R_cold_ohm:.6g} ohm, P_scale = {constants.P_scale_W:.6g} W, "
            f"D_scale = {constants.D_scale_mm:.6g} mm */\n#include \"{PREFIX}.h\"\n\n"
            f"const {PREFIX}_wire_t {PREFIX}_wire_{wire} = {{\n    {body},\n    {_floats(fields[-1:])}\n}};\n")


_F32P = np.ctypeslib.ndpointer(np.float32, flags="C_CONTIGUOUS")


def c_wire_set_sources(n_inputs: int, h1_units: int, last_units: int) -> dict[str, str]:
    """``sma_shared_wire_set.{h,c}``: the calibration type and the function that fills a wire's constants at
    run time from it and the physical constants (the same sources for every wire; :func:`wire_fields` in C)."""
    F, H1, L = n_inputs, h1_units, last_units
    header = f"""/* {PREFIX}_wire_set: a wire's {PREFIX}_wire_t at run time (generated by smasense; do not edit).
 * The calibration (sma_shared_calibration_<wire>.c) does not depend on the wire's physical constants; firmware
 * reads the cold resistance at power-up (the first 50 ms of the sensing current: R = v / i) and takes P_scale
 * and D_scale from the run card, then calls {PREFIX}_wire_set and {PREFIX}_stream_init with the result. */
#ifndef {PREFIX.upper()}_WIRE_SET_H
#define {PREFIX.upper()}_WIRE_SET_H
#include "{PREFIX}.h"

typedef struct {{
    float input_gain[{F}];                  /* the calibration's gain of R / R_cold and P / P_scale */
    float input_offset[{F}];                /* network input offset (standardization folded in) */
    float h1_bias[{H1}];                    /* H1 bias, input normalization folded in */
    float out_W[{L}];                       /* the output neuron per unit of D_scale: strain [%] */
    float out_b;
}} {PREFIX}_calibration_t;

/* wire = calibration with gain / (R_cold_ohm, P_scale_W) and the output neuron times D_scale_mm.
 * Returns 0, or -1 (wire unchanged) where a constant is not a positive normal float (NaN, Inf, zero, negative or
 * subnormal: R_cold = 1e-39 would divide a gain to Inf) or a computed field is not finite (an overflow). */
int {PREFIX}_wire_set({PREFIX}_wire_t *wire, const {PREFIX}_calibration_t *calibration,
                      float R_cold_ohm, float P_scale_W, float D_scale_mm);

#endif
"""
    source = f"""/* {PREFIX}_wire_set (generated by smasense; do not edit). */
#include <float.h>
#include "{PREFIX}_wire_set.h"

/* false for NaN, Inf, zero, negative and subnormal values */
static int positive_normal(float x) {{ return x >= FLT_MIN && x <= FLT_MAX; }}
/* x, or flags an overflow to Inf (or a NaN) in *ok */
static float checked(float x, int *ok) {{ *ok &= (x >= -FLT_MAX && x <= FLT_MAX); return x; }}

int {PREFIX}_wire_set({PREFIX}_wire_t *wire, const {PREFIX}_calibration_t *calibration,
                      float R_cold_ohm, float P_scale_W, float D_scale_mm) {{
    if (!positive_normal(R_cold_ohm) || !positive_normal(P_scale_W) || !positive_normal(D_scale_mm)) return -1;
    const float scale[{F}] = {{ R_cold_ohm, P_scale_W }};
    {PREFIX}_wire_t out;
    int ok = 1;
    for (int f = 0; f < {F}; f++) {{
        out.input_gain[f] = checked(calibration->input_gain[f] / scale[f], &ok);
        out.input_offset[f] = checked(calibration->input_offset[f], &ok);
    }}
    for (int o = 0; o < {H1}; o++) out.h1_bias[o] = checked(calibration->h1_bias[o], &ok);
    for (int k = 0; k < {L}; k++) out.out_W_mm[k] = checked(D_scale_mm * calibration->out_W[k], &ok);
    out.out_b_mm = checked(D_scale_mm * calibration->out_b, &ok);
    if (!ok) return -1;
    *wire = out;
    return 0;
}}
"""
    return {f"{PREFIX}_wire_set.h": header, f"{PREFIX}_wire_set.c": source}


def c_calibration_source(wire: str, calibration: np.ndarray, n_inputs: int, h1_units: int) -> str:
    """``const sma_shared_calibration_t sma_shared_calibration_<wire>``, the fields of :func:`c_wire_calibration`."""
    body = _struct_body(calibration, n_inputs, h1_units)
    return (f"/* {wire}: calibration of the shared model, without the wire's physical constants (generated by "
            f"smasense):\n * {PREFIX}_wire_set(&wire, &{PREFIX}_calibration_{wire}, R_cold_ohm, P_scale_W, "
            f"D_scale_mm) */\n#include \"{PREFIX}_wire_set.h\"\n\n"
            f"const {PREFIX}_calibration_t {PREFIX}_calibration_{wire} = {{\n    {body},\n    "
            f"{_floats(calibration[-1:])}\n}};\n")


def c_wire_set(library: Path, calibration: np.ndarray, R_cold_ohm: float, P_scale_W: float,
               D_scale_mm: float) -> np.ndarray | None:
    """Host call of the built ``sma_shared_wire_set``: the wire's fields, or None where it refuses the constants."""
    fn = ctypes.CDLL(str(library))[f"{PREFIX}_wire_set"]
    fn.argtypes = [_F32P, _F32P, ctypes.c_float, ctypes.c_float, ctypes.c_float]
    fn.restype = ctypes.c_int
    out = np.zeros(len(calibration), np.float32)
    status = fn(out, np.ascontiguousarray(calibration, np.float32), R_cold_ohm, P_scale_W, D_scale_mm)
    return out if status == 0 else None


class WireHostModel(HostModel):
    """The shared C model on the host with one wire's constants (the stream and net take them)."""

    def __init__(self, library: Path, window: int, inputs: int, fields: np.ndarray):
        self._wire = np.ascontiguousarray(fields, dtype=np.float32)
        super().__init__(library, PREFIX, window, inputs)
        self._net_batch.argtypes = [_F32P, _F32P, ctypes.c_int, _F32P]

    def reset(self) -> None:
        self._init.argtypes = [ctypes.c_void_p, _F32P]   # (state, wire): set here, HostModel's init calls reset
        self._init(self._state, self._wire)

    def net(self, windows: np.ndarray) -> np.ndarray:
        """Physical-unit windows: mapped to the network's inputs (gain * value + offset, what the stream does
        before its window ring), then ``sma_shared_net``."""
        F = self.inputs
        w = np.ascontiguousarray(windows * self._wire[:F] + self._wire[F:2 * F], dtype=np.float32)
        out = np.empty(len(w), dtype=np.float32)
        self._net_batch(self._wire, w, len(w), out)
        return out


def shipped_constants(c_file: Path, type_name: str, symbol: str, n_floats: int, build_dir: Path) -> np.ndarray:
    """The const struct ``symbol`` (``n_floats`` floats) as the generated file ``c_file`` defines it: the file
    itself is compiled (included verbatim by a one-function accessor), so the parity checks what ships, not the
    arrays it was generated from."""
    accessor = build_dir / f"{symbol}_accessor.c"
    accessor.write_text(f'#include <string.h>\n#include "{Path(c_file).resolve()}"\n'
                        f"unsigned {symbol}_floats(void);\nvoid {symbol}_copy(float *out);\n"
                        f"unsigned {symbol}_floats(void) {{ return (unsigned)(sizeof {symbol} / sizeof(float)); }}\n"
                        f"void {symbol}_copy(float *out) {{ memcpy(out, &{symbol}, sizeof {symbol}); }}\n")
    lib = ctypes.CDLL(str(compile_shared(accessor, build_dir / f"{symbol}_accessor.so")))
    count = getattr(lib, f"{symbol}_floats")
    count.restype = ctypes.c_uint
    if int(count()) != n_floats:
        raise SmasenseError(f"{c_file}: {type_name} {symbol} holds {int(count())} floats, the model needs {n_floats}")
    copy = getattr(lib, f"{symbol}_copy")
    copy.argtypes = [_F32P]
    out = np.zeros(n_floats, np.float32)
    copy(out)
    return out


def shipped_parity(c_dir: Path, wire: str, constants: WireConstants, window: int, n_fields: int,
                   windows: np.ndarray, reference_mm: np.ndarray, build_dir: Path) -> tuple[dict, WireHostModel]:
    """Host parity of the shipped C files with ``reference_mm`` (onnxruntime's output on ``windows``);
    ``n_fields``: the floats of ``sma_shared_wire_t`` (and of the calibration: the same layout):

    - ``c_net_vs_onnxruntime_max_abs_mm``: the network with the wire's constants as ``sma_shared_wire_<wire>.c``
      defines them;
    - ``c_wire_set_vs_onnxruntime_max_abs_mm``: the network with the constants ``sma_shared_wire_set`` fills
      at run time from ``sma_shared_calibration_<wire>.c`` and the physical constants (Inf where it refuses).

    Returns the figures and the host model with the shipped constants (for the stream checks)."""
    n_inputs = windows.shape[-1]
    build_dir = Path(tempfile.mkdtemp(dir=build_dir))   # new library paths: dlopen would reuse a loaded one
    library = compile_shared(c_dir / f"{PREFIX}.c", build_dir / f"{PREFIX}.so")
    baked = shipped_constants(c_dir / f"{PREFIX}_wire_{wire}.c", f"{PREFIX}_wire_t", f"{PREFIX}_wire_{wire}",
                              n_fields, build_dir)
    calibration = shipped_constants(c_dir / f"{PREFIX}_calibration_{wire}.c", f"{PREFIX}_calibration_t",
                                    f"{PREFIX}_calibration_{wire}", n_fields, build_dir)
    host = WireHostModel(library, window, n_inputs, baked)
    figures = {"c_net_vs_onnxruntime_max_abs_mm": float(np.max(np.abs(host.net(windows) - reference_mm)))}
    set_fields = c_wire_set(compile_shared(c_dir / f"{PREFIX}_wire_set.c", build_dir / "wire_set.so"), calibration,
                            constants.R_cold_ohm, constants.P_scale_W, constants.D_scale_mm)
    figures["c_wire_set_vs_onnxruntime_max_abs_mm"] = math.inf if set_fields is None else float(np.max(np.abs(
        WireHostModel(library, window, n_inputs, set_fields).net(windows) - reference_mm)))
    return figures, host


def export_onnx_with_wire(net: SelfSensingNet, norm: Normalization, window_samples: int, example_wire: np.ndarray,
                          path: Path) -> Path:
    import onnx

    for name in ("onnx_ir", "onnxscript", "torch.onnx", "torch._export"):
        logging.getLogger(name).setLevel(logging.ERROR)
    model = WireInputNet(net, norm).eval()
    window = torch.tensor(np.asarray(norm.mean, np.float32)).expand(2, window_samples, -1).contiguous() \
        * torch.tensor(example_wire[:2])
    path.parent.mkdir(parents=True, exist_ok=True)
    batch = torch.export.Dim("batch", min=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        program = torch.onnx.export(model, (window, torch.tensor(example_wire)), dynamo=True,
                                    input_names=["window", "wire"], output_names=["d_mm"],
                                    dynamic_shapes={"window": {0: batch}, "wire": {}}, external_data=False,
                                    verbose=False)
    program.save(str(path), external_data=False)
    onnx.checker.check_model(onnx.load(str(path)), full_check=True)
    return path


def export_shared_onnx(net: SelfSensingNet, shared_card: dict, path: Path) -> Path:
    """The shared model's ONNX file: the same for every wire (its constants are the ``wire`` input), so the
    stage exports it once (torch's exporter takes ~10 s) and every calibrated export carries a copy."""
    example = wire_vector(WireConstants(1.0, 1.0, 1.0), Calibration.identity(net.spec))
    return export_onnx_with_wire(net, Normalization.from_dict(shared_card["normalization"]), net.spec.window_samples,
                                 example, path)


def export_calibrated(net: SelfSensingNet, shared_card: dict, wire: str, constants: WireConstants, calib: Calibration,
                      test_windows: np.ndarray, test_logs: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
                      out_dir: Path, tolerance_mm: dict, extra: dict | None = None,
                      shared_onnx: Path | None = None) -> dict:
    """Write the calibrated export of ``wire`` and check its parity; returns ``calibrated.json``'s content.

    ``test_windows``: physical-unit windows ``(n, W, F)``; ``test_logs``: raw ``(v_V, i_mA, segment)`` runs;
    ``shared_onnx``: :func:`export_shared_onnx`'s file of this shared model, copied (None: exported here);
    either way its parity with this wire's torch model is checked."""
    from smasense.export.stage import c_stream, edge_input_outputs, python_stream_reference

    norm = Normalization.from_dict(shared_card["normalization"])
    W, F = net.spec.window_samples, net.spec.n_inputs
    model = PhysicalCalibratedNet(net, norm, constants, calib).eval()
    vector = wire_vector(constants, calib)
    onnx_path = out_dir / "model.onnx"
    if shared_onnx is None:
        export_shared_onnx(net, shared_card, onnx_path)
    else:
        atomic_write_bytes(onnx_path, Path(shared_onnx).read_bytes())
    ort = onnx_session(onnx_path)
    ort_out = np.concatenate([ort.run(None, {"window": test_windows[k:k + 65536], "wire": vector})[0]
                              for k in range(0, len(test_windows), 65536)])
    with torch.inference_mode():
        torch_out = model(torch.from_numpy(test_windows)).numpy()
    result: dict = {"wire": wire, "constants": constants.to_dict(), "calibration": calib.to_dict(),
                    "onnx_wire_vector": list(WIRE_VECTOR), **(extra or {}),
                    "onnx_vs_torch_max_abs_mm": float(np.max(np.abs(ort_out - torch_out))),
                    "test_windows": int(len(test_windows))}
    c_dir = out_dir / "c"
    for name, text in generate_c(net, {**shared_card, "wire": "any (shared)"}, PREFIX, wire_constants=True).items():
        atomic_write_bytes(c_dir / name, text.encode())
    fields = c_wire_constants(net, norm, constants, calib)   # written here, read back as compiled for the parity
    atomic_write_bytes(c_dir / f"{PREFIX}_wire_{wire}.c",
                       c_wire_source(wire, fields, constants, F, net.spec.h1_units).encode())
    calibration = c_wire_calibration(net, norm, calib).astype(np.float32)   # the run-time route to the same fields
    for name, text in c_wire_set_sources(F, net.spec.h1_units, net.spec.last_hidden_units).items():
        atomic_write_bytes(c_dir / name, text.encode())
    atomic_write_bytes(c_dir / f"{PREFIX}_calibration_{wire}.c",
                       c_calibration_source(wire, calibration, F, net.spec.h1_units).encode())
    settings = FeatureSettings.from_config(OmegaConf.create({
        "sample_rate_Hz": shared_card["sample_rate_Hz"], "window": shared_card["window"],
        "filter": {k: shared_card["filter"][k] for k in ("window_samples", "sigma_samples")},
        "low_current": shared_card["low_current"]}))
    with tempfile.TemporaryDirectory() as tmp:
        figures, host = shipped_parity(c_dir, wire, constants, W, len(fields), test_windows, ort_out,
                                       Path(tmp))
        result.update(figures)
        worst, ticks = 0.0, 0
        for v, i, seg in test_logs:
            ends, ref = python_stream_reference(v, i, seg, settings, model, list(net.spec.inputs))
            out, ready = c_stream(host, v, i, seg)
            if not np.all(ready[ends]):
                raise SmasenseError(f"{PREFIX} ({wire}): the C stream is not ready where the Python pipeline has windows")
            worst = max(worst, float(np.max(np.abs(out[ends] - ref))) if len(ends) else 0.0)
            ticks += len(v)
        result["c_stream_vs_python_max_abs_mm"] = worst
        result["c_stream_ticks_compared"] = ticks
        v, i, _ = test_logs[0]
        result["edge_inputs_max_abs_output_mm"] = edge_input_outputs(host, float(np.median(v)), float(np.median(i)))
    result["checks"] = {
        "onnx_parity": result["onnx_vs_torch_max_abs_mm"] <= tolerance_mm["onnx_vs_torch"],
        "c_net_parity": result["c_net_vs_onnxruntime_max_abs_mm"] <= tolerance_mm["c_net_vs_onnxruntime"],
        "c_wire_set_parity": result["c_wire_set_vs_onnxruntime_max_abs_mm"] <= tolerance_mm["c_net_vs_onnxruntime"],
        "c_stream_parity": result["c_stream_vs_python_max_abs_mm"] <= tolerance_mm["c_stream_vs_python"],
        "edge_inputs_finite": all(np.isfinite(x) for x in result["edge_inputs_max_abs_output_mm"].values()),
    }
    atomic_write_bytes(out_dir / "calibrated.json", json.dumps(result, indent=2).encode())
    if not all(result["checks"].values()):
        raise SmasenseError(f"{out_dir}: calibrated export checks failed: {result['checks']}")
    return result
