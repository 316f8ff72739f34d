"""Dependency-free C99 for a trained self-sensing network and its streaming front end.

``generate_c(net, card, prefix)`` returns ``{"<prefix>.h": ..., "<prefix>.c": ...}``:

- ``float <prefix>_net(const float window[W][F])``: the network on a window in physical units (R [Ω],
  P [W], oldest first), normalization inside; returns D [mm];
- ``<prefix>_stream_init`` / ``float <prefix>_stream_step(state, v_V, i_mA, &ready)``: what the
  microcontroller runs once per 1 ms tick: R = v/i with the low-current hold, P = v i, the causal
  half-Gaussian filter, the window ring buffer, then the network.

Weights are ``static const`` (flash), state is the caller's struct (no malloc, no globals), loops have
fixed bounds (no data-dependent loops), and no input (NaN, Inf, zero or negative current, out of
range) can produce a NaN or Inf output. Not even ``math.h`` is needed: the sigmoid is a minimax rational
function (max error 2.8e-7) whose offset and scale live in the weights that read it; the exp-based form,
``sigmoid="expf"``, is kept for comparison.

``generate_c(..., wire_constants=True)``: the shared multi-wire model (smasense.nets.shared), one binary for
every calibrated wire: the caller passes a ``<prefix>_wire_t`` of per-wire constants (input gain and offset,
H1's bias, the output neuron's weights and bias; smasense.export.calibrated writes them) to ``<prefix>_stream_init`` and
``<prefix>_net``.
"""

from __future__ import annotations

import numpy as np

from smasense.errors import SmasenseError
from smasense.features.filter import half_gaussian_weights
from smasense.nets.architectures import SelfSensingNet
from smasense.nets.layers import Dense, Elman

INPUT_CLAMP_STD = 10.0  # streaming inputs are clamped to the training mean +- 10 standard deviations


def _floats(values) -> str:
    """``values`` as C float literals, six to a line. A NaN or infinity has no C literal and is no model's
    constant (a diverged training, a zero standard deviation): an error, never a silent 0.0f."""
    flat = np.asarray(values, dtype=np.float32).ravel()
    bad = np.flatnonzero(~np.isfinite(flat))
    if bad.size:
        raise SmasenseError(f"C export: {bad.size} of {flat.size} constants are not finite (first at index "
                            f"{bad[0]}: {flat[bad[0]]}): a diverged training or a zero spread in the data")
    items = [f"{float(v)!r}f" for v in flat]
    return ",\n    ".join(", ".join(items[i:i + 6]) for i in range(0, len(items), 6))


def _array(name: str, values: np.ndarray) -> str:
    """A ``static const float`` array of one or two dimensions (rows in their own braces)."""
    a = np.asarray(values, dtype=np.float32)
    dims = "".join(f"[{d}]" for d in a.shape)
    if a.ndim == 1:
        return f"static const float {name}{dims} = {{\n    {_floats(a)}\n}};\n"
    rows = ",\n    ".join("{ " + _floats(row).replace("\n    ", "\n      ") + " }" for row in a)
    return f"static const float {name}{dims} = {{\n    {rows}\n}};\n"


def _matvec(acc: str, weights_t: str, n_in: int, n_out: int, src: str) -> str:
    """``acc[o] += sum_k W[o][k] src[k]`` with W stored transposed ``[k][o]``: each input is read once and
    the accumulators stay in FPU registers (the loops are fully unrolled: fixed sizes, no branches)."""
    return f"""    SMA_UNROLL({n_in})
    for (int k = 0; k < {n_in}; ++k) {{
        const float xk = {src}[k];
        SMA_UNROLL({n_out})
        for (int o = 0; o < {n_out}; ++o) {acc}[o] = SMA_FMA({weights_t}[k][o], xk, {acc}[o]);
    }}
"""


def _dense_code(name: str, layer: Dense, n_in: int, src: str, dst: str, bias: str | None = None) -> str:
    act = "sma_sigmoid" if layer.activation == "sigmoid" else "sma_relu"
    n_out = layer.linear.out_features
    return (f"    float {dst}_acc[{n_out}];\n    SMA_UNROLL({n_out})\n"
            f"    for (int o = 0; o < {n_out}; ++o) {dst}_acc[o] = {bias or f'{name}_b[o]'};\n"
            + _matvec(f"{dst}_acc", f"{name}_Wt", n_in, n_out, src)
            + f"    SMA_UNROLL({n_out})\n    for (int o = 0; o < {n_out}; ++o) {dst}[o] = {act}({dst}_acc[o]);\n")


def _h1_folded(net: SelfSensingNet, mean: np.ndarray, std: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """H1's input weights and bias with the input normalization ``(x - mean) / std`` folded in
    (W' = W / std, b' = b - W' mean); H1 reads plain values, so no sigmoid encoding enters here."""
    lin = net.h1.input if isinstance(net.h1, Elman) else net.h1.linear
    W = lin.weight.detach().double().numpy()
    b = lin.bias.detach().double().numpy()
    reps = W.shape[1] // len(mean)  # the flat layer sees the window row by row
    W = W / np.tile(std, reps)
    return W, b - W @ np.tile(mean, reps)


def h1_bias_folded(net: SelfSensingNet, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    """H1's bias as :func:`_weights` stores it (``h1_b``): what a wire's ``h1_bias`` starts from."""
    return _h1_folded(net, mean, std)[1]


def _weights(net: SelfSensingNet, mean: np.ndarray, std: np.ndarray, sigmoid_encoding: tuple[float, float],
             wire_constants: bool = False) -> str:
    """The layers' weights as C arrays, transposed to ``[input][output]``; the input normalization
    ``(x - mean) / std`` is folded into the first layer (W' = W / std, b' = b - W' mean).

    A sigmoid layer stores ``g`` with ``sigmoid = offset + scale g`` (``sigmoid_encoding``, what the C's
    sigmoid form returns): every consumer of that layer gets W' = scale W and b' = b + offset W 1, so no
    instruction undoes the encoding. A recurrent layer's own U h_(t-1) term exists from t = 1 on (h_0 = 0),
    so its offset goes into a second bias, ``<name>_bU``, used from t = 1.

    ``wire_constants``: H1's bias is the wire's (``wire->h1_bias``, from :func:`h1_bias_folded`), not a
    flash table; a recurrent H1 keeps only the wire-independent part of ``h1_bU``, ``h1_bU_delta`` =
    offset U 1, added to the wire's bias from t = 1.
    """
    layers = [("h1", net.h1)] + ([("h2", net.h2)] if net.h2 is not None else [])
    out = []
    encoding_in = (0.0, 1.0)  # the network input: plain values
    for name, layer in layers:
        encoding = sigmoid_encoding if layer.activation == "sigmoid" else (0.0, 1.0)
        if name == "h1":
            W, b = _h1_folded(net, mean, std)
        else:
            lin = layer.input if isinstance(layer, Elman) else layer.linear
            W = lin.weight.detach().double().numpy()
            b = lin.bias.detach().double().numpy()
        b = b + encoding_in[0] * W.sum(axis=1)
        per_wire = wire_constants and name == "h1"   # the bias comes with the wire
        W = W * encoding_in[1]
        out.append(_array(f"{name}_Wt", W.T))
        if not per_wire:
            out.append(_array(f"{name}_b", b))
        if isinstance(layer, Elman):
            U = layer.recurrent.weight.detach().double().numpy()
            out.append(_array(f"{name}_Ut", (U * encoding[1]).T))
            if encoding[0] and per_wire:
                out.append(_array(f"{name}_bU_delta", encoding[0] * U.sum(axis=1)))
            elif encoding[0]:
                out.append(_array(f"{name}_bU", b + encoding[0] * U.sum(axis=1)))
        encoding_in = encoding
    if not wire_constants:   # with a wire, the output neuron is the wire's (output_folded)
        w_out, b_out = _output_encoded(net.out.weight.detach().double().numpy()[0],
                                       float(net.out.bias.detach().double()[0]), encoding_in)
        out.append(_array("out_W", w_out))
        out.append(f"static const float out_b = {float(np.float32(b_out))!r}f;\n")
    return "".join(out)


def _output_encoded(w_out: np.ndarray, b_out: float, encoding_in: tuple[float, float]) -> tuple[np.ndarray, float]:
    """The output neuron's weights and bias on the encoded last layer (see _weights)."""
    return w_out * encoding_in[1], b_out + encoding_in[0] * float(w_out.sum())


def output_folded(net: SelfSensingNet, w_out: np.ndarray, b_out: float, sigmoid: str = "rational") -> tuple[np.ndarray, float]:
    """An output neuron ``relu(w_out h + b_out)`` on ``net``'s last hidden layer as the C stores it (the
    sigmoid encoding of that layer folded in): what a wire's ``out_W_mm`` and ``out_b_mm`` are."""
    last = net.h2 if net.h2 is not None else net.h1
    encoding = SIGMOIDS[sigmoid][1] if last.activation == "sigmoid" else (0.0, 1.0)
    return _output_encoded(np.asarray(w_out, np.float64), float(b_out), encoding)


def _indent(code: str, spaces: int = 4) -> str:
    return "".join(" " * spaces + line if line.strip() else line for line in code.splitlines(keepends=True))


def _elman_code(name: str, layer: Elman, n_in: int, steps: int, src: str, dst_seq: str | None,
                encoded_offset: bool, bias: str | None = None) -> str:
    """An Elman layer over ``steps`` inputs ``src[t]``; leaves the last state in ``<name>`` (and every state
    in ``dst_seq`` if given, for a recurrent layer on top). The first step (h_0 = 0: no U term) is written
    apart from the loop over the others, so no step tests ``t``; from t = 1 the bias is ``<name>_bU`` where
    the sigmoid's offset reaches U (see _weights). ``bias``: the C of a per-wire bias element ``o`` instead
    of ``<name>_b[o]`` (then ``<name>_bU_delta[o]`` is added to it from t = 1)."""
    act = "sma_sigmoid" if layer.activation == "sigmoid" else "sma_relu"
    H = layer.n_hidden

    def step(t: str, recurrent: bool) -> str:
        if bias:
            init = f"{bias} + {name}_bU_delta[o]" if recurrent and encoded_offset else bias
        else:
            init = f"{name}_bU[o]" if recurrent and encoded_offset else f"{name}_b[o]"
        keep = f"    SMA_UNROLL({H})\n    for (int o = 0; o < {H}; ++o) {dst_seq}[{t}][o] = {name}[o];\n" if dst_seq else ""
        return (f"{{\n    float acc[{H}];\n    SMA_UNROLL({H})\n    for (int o = 0; o < {H}; ++o) acc[o] = {init};\n"
                + _matvec("acc", f"{name}_Wt", n_in, H, f"{src}[{t}]")
                + (_matvec("acc", f"{name}_Ut", H, H, name) if recurrent else "")
                + f"    SMA_UNROLL({H})\n    for (int o = 0; o < {H}; ++o) {name}[o] = {act}(acc[o]);\n" + keep + "}\n")

    return (f"    float {name}[{H}];\n" + _indent(step("0", recurrent=False))
            + f"    for (int t = 1; t < {steps}; ++t) " + _indent(step("t", recurrent=True)).lstrip())


def _network_body(net: SelfSensingNet, sigmoid_offset: float, wire_constants: bool = False) -> str:
    spec = net.spec
    h1_bias = "wire->h1_bias[o]" if wire_constants else None
    W, F, H1 = spec.window_samples, spec.n_inputs, spec.h1_units
    code = ["    const float (*x)[" + str(F) + "] = window;   /* normalization is folded into h1's weights */\n"]
    seq = bool(spec.h2_units) and spec.h2_kind == "recurrent"
    if spec.h1_kind == "simple":
        code.append(f"    float h1[{H1}];\n" + _dense_code("h1", net.h1, F, f"x[{W - 1}]", "h1", h1_bias))
    elif spec.h1_kind == "flat":
        code.append(f"    const float *xf = &x[0][0];\n    float h1[{H1}];\n" + _dense_code("h1", net.h1, W * F, "xf", "h1", h1_bias))
    else:
        if seq:
            code.append(f"    float h1_seq[{W}][{H1}];\n")
        code.append(_elman_code("h1", net.h1, F, W, "x", "h1_seq" if seq else None,
                                bool(sigmoid_offset) and net.h1.activation == "sigmoid", h1_bias))
    last, last_n = "h1", H1
    if spec.h2_units:
        H2 = spec.h2_units
        if spec.h2_kind == "simple":
            code.append(f"    float h2[{H2}];\n" + _dense_code("h2", net.h2, H1, "h1", "h2"))
        else:
            code.append(_elman_code("h2", net.h2, H1, W, "h1_seq", None,
                                    bool(sigmoid_offset) and net.h2.activation == "sigmoid"))
        last, last_n = "h2", H2
    w, b = ("wire->out_W_mm", "wire->out_b_mm") if wire_constants else ("out_W", "out_b")
    code.append(f"""    float y = {b};
    SMA_UNROLL({last_n})
    for (int k = 0; k < {last_n}; ++k) y = SMA_FMA({w}[k], {last}[k], y);
    return sma_relu(y);
""")
    return "".join(code)


# The C of each sigmoid form; ``generate_c(..., sigmoid=...)`` picks one (the benchmark compares them).
_EXPF_SIGMOID = """/* exp(x) for float: Cody-Waite range reduction and a degree-6 polynomial (~1 ulp); saturates
 * instead of overflowing, and maps NaN to exp(-87). No branches but the two clamps. */
SMA_INLINE float sma_expf(float x) {
    if (!(x > -87.0f)) x = -87.0f;
    if (x > 88.0f) x = 88.0f;
    union { float f; unsigned int u; } k, scale;
    k.f = SMA_FMA(x, 1.44269504088896341f, 12582912.0f);   /* 1.5 * 2^23: rounds x / ln 2 to an integer */
    float fn = k.f - 12582912.0f;
    int n = (int)(k.u - 0x4B400000u);
    float r = SMA_FMA(fn, -0.693359375f, x);               /* Cody-Waite: x - n ln 2 in two steps */
    r = SMA_FMA(fn, 2.12194440e-4f, r);
    float p = SMA_FMA(1.3888888889e-3f, r, 8.3333333333e-3f);   /* 1/720, 1/120: r^7/5040 < 1.2e-7 */
    p = SMA_FMA(p, r, 4.1666666667e-2f);
    p = SMA_FMA(p, r, 1.6666666667e-1f);
    p = SMA_FMA(p, r, 5.0e-1f);
    p = SMA_FMA(p, r * r, r) + 1.0f;
    scale.u = (unsigned int)(n + 127) << 23;
    return p * scale.f;
}

SMA_INLINE float sma_sigmoid(float x) { return 1.0f / (1.0f + sma_expf(-x)); }
"""

# sigmoid(x) = 1/2 + x P(x^2) / Q(x^2) on |x| <= 16, clamped outside: a minimax rational fit of
# tanh(x/2)/2 (scripts/fit_sigmoid.py: fit error 6.7e-8, clamp tail 1.1e-7; 2.8e-7 in float32 against the
# float64 sigmoid, the expf form above 9.8e-8). P and Q have only real negative roots in y = x^2, so they
# are evaluated as products of positive factors (no cancellation): (y + a) and monic quadratics, each
# quadratic one addition and one FMA. The C returns g = x P'(y) / Q(y) with P = p3 P'; the consumers'
# weights take sigmoid = 1/2 + p3 g (see _weights): 15 instead of ~35 Cortex-M7 instructions per sigmoid.
RATIONAL_SIGMOID_CLAMP = 16.0
RATIONAL_SIGMOID_P = (264247728.0, 8530604.0, 48525.875, 46.67296600341797)   # y^0 .. y^3
RATIONAL_SIGMOID_Q = (1056991616.0, 122204424.0, 1569711.5, 3913.241455078125)  # y^0 .. y^3; y^4 has 1


def _factors() -> tuple[float, tuple[float, float], list[tuple[float, float]]]:
    """(a, (c1, c0), [(d1, d0), (e1, e0)]): P = p3 (y + a)(y^2 + c1 y + c0), Q = the two quadratics."""
    p_roots = np.sort(-np.roots(RATIONAL_SIGMOID_P[::-1]).real)        # positive: the roots are -a, ...
    q_roots = np.sort(-np.roots([*RATIONAL_SIGMOID_Q, 1.0][::-1]).real)
    quad = lambda r1, r2: (r1 + r2, r1 * r2)  # noqa: E731  (y + r1)(y + r2)
    return p_roots[0], quad(p_roots[1], p_roots[2]), [quad(q_roots[0], q_roots[3]), quad(q_roots[1], q_roots[2])]


def _rational_sigmoid_code() -> str:
    a, (c1, c0), ((d1, d0), (e1, e0)) = _factors()
    f = lambda v: f"{float(np.float32(v))!r}f"  # noqa: E731
    X = RATIONAL_SIGMOID_CLAMP
    return f"""/* g(x) with sigmoid(x) = 1/2 + {RATIONAL_SIGMOID_P[3]!r} g(x): a minimax rational fit on |x| <= {X!r}, clamped
 * outside, max error 2.8e-7 (smasense scripts/fit_sigmoid.py); NaN -> g(-{X!r}). The weights that read a
 * sigmoid layer hold the 1/2 and the scale. Products of positive factors: no cancellation. */
SMA_INLINE float sma_sigmoid(float x) {{
    x = SMA_MIN(SMA_MAX(x, -{X!r}f), {X!r}f);
    const float y = x * x, y2 = y * y;
    const float p = (y + {f(a)}) * SMA_FMA({f(c1)}, y, y2 + {f(c0)});
    const float q = SMA_FMA({f(d1)}, y, y2 + {f(d0)}) * SMA_FMA({f(e1)}, y, y2 + {f(e0)});
    return (x * p) / q;
}}
"""


# form -> (C code, (offset, scale)): sma_sigmoid returns g with sigmoid = offset + scale g
SIGMOIDS = {"rational": (_rational_sigmoid_code(), (0.5, RATIONAL_SIGMOID_P[3])), "expf": (_EXPF_SIGMOID, (0.0, 1.0))}


def _wire_type(prefix: str, n_inputs: int, h1_units: int, last_units: int) -> str:
    """``<prefix>_wire_t``: the per-wire constants of the shared model (smasense.export.calibrated)."""
    return f"""/* Per-wire constants (smasense.export.calibrated writes them for each calibrated wire). */
typedef struct {{
    float input_gain[{n_inputs}];                  /* network input f = gain * filtered signal + offset */
    float input_offset[{n_inputs}];
    float h1_bias[{h1_units}];                    /* H1 bias, input normalization folded in */
    float out_W_mm[{last_units}];                   /* the output neuron: D = relu(out_W h + out_b) [mm] */
    float out_b_mm;
}} {prefix}_wire_t;

"""


def _header(net: SelfSensingNet, card: dict, prefix: str, wire_constants: bool = False) -> str:
    """``<prefix>.h``: sizes, the network and streaming prototypes, the state struct, the FMA macro."""
    spec = net.spec
    W, F = spec.window_samples, spec.n_inputs
    lag = int(card["window"]["lag_samples"])
    span = (W - 1) * lag
    n_taps = int(card["filter"]["window_samples"])
    P = prefix.upper()
    wire_arg = f"const {prefix}_wire_t *wire, " if wire_constants else ""   # the extra first argument
    wire_type = _wire_type(prefix, F, spec.h1_units, spec.last_hidden_units) if wire_constants else ""
    wire_note = " (with a wire: the inputs gain * value + offset, as the stream feeds them)" if wire_constants else ""
    wire_copy = f"\n    {prefix}_wire_t wire;                    /* a copy: the caller's may go away */" if wire_constants else ""
    init_wire = f", const {prefix}_wire_t *wire" if wire_constants else ""
    return f"""/* {prefix}: self-sensing network {spec.name} for wire {card['wire']} (generated by smasense; do not edit).
 * Inputs: window of {W} samples {lag} ticks apart, oldest first, of {', '.join(spec.inputs)} (physical units).
 * Output: displacement estimate in mm. C99, no dynamic memory, no global state, no libm. */
#ifndef {P}_H
#define {P}_H

#define {P}_WINDOW {W}
#define {P}_INPUTS {F}
#define {P}_LAG_TICKS {lag}
#define {P}_SPAN_TICKS {span}
#define {P}_FILTER_TAPS {n_taps}
#define {P}_READY_TICKS {span + n_taps + 1}   /* as the Python pipeline: window past the filter warm-up */

{wire_type}/* The network alone: window[t][f] in physical units, normalization inside{wire_note}. */
float {prefix}_net({wire_arg}const float window[{P}_WINDOW][{P}_INPUTS]);

/* Streaming: one raw (v, i) sample per 1 ms tick. */
typedef struct {{
    float raw_R[2 * {P}_FILTER_TAPS];          /* doubled rings: a window is one contiguous read */
    float raw_P[2 * {P}_FILTER_TAPS];
    float filt[2 * ({P}_SPAN_TICKS + 1)][{P}_INPUTS];
    unsigned head_raw, head_filt;
    unsigned ticks;                            /* ticks seen, saturating */
    unsigned valid_ticks;                      /* ticks since the first sample with a defined R */
    float last_R, last_P;{wire_copy}
}} {prefix}_stream_t;

void {prefix}_stream_init({prefix}_stream_t *s{init_wire});
/* Returns the estimate [mm] (0 until *ready: {P}_READY_TICKS ticks of history). Never NaN or Inf. */
float {prefix}_stream_step({prefix}_stream_t *s, float v_V, float i_mA, int *ready);

/* Host conveniences (tests, closed-loop simulation): many windows or many ticks in one call. */
void {prefix}_net_batch({wire_arg}const float *windows, int n, float *out);
void {prefix}_stream_run({prefix}_stream_t *s, const float *v_V, const float *i_mA, int n, float *out, int *ready);
unsigned {prefix}_stream_size(void);

#endif
#if defined(__ARM_FEATURE_FMA)
#define SMA_FMA(a, b, c) __builtin_fmaf((a), (b), (c))   /* one VFMA on the Cortex-M7's FPU */
#else
#define SMA_FMA(a, b, c) ((a) * (b) + (c))
#endif
"""


def _prelude(sigmoid: str) -> str:
    """Macros and the activation functions, ahead of the tables and the code."""
    if sigmoid not in SIGMOIDS:
        raise ValueError(f"unknown sigmoid form {sigmoid!r}; choose from {sorted(SIGMOIDS)}")
    return """#define SMA_FINITE(x) (((x) - (x)) == 0.0f)   /* false for NaN and +-Inf */
#if defined(__GNUC__)
#define SMA_PRAGMA(x) _Pragma(#x)
#define SMA_UNROLL(n) SMA_PRAGMA(GCC unroll n)   /* fixed-size loops, fully unrolled: no loop overhead */
#define SMA_INLINE static inline __attribute__((always_inline))
#else
#define SMA_UNROLL(n)
#define SMA_INLINE static inline
#endif
/* GCC's pre-allocation scheduling interleaves a layer's independent sigmoids and runs out of the FPU's 32
 * registers (spills: ~1,400 more Cortex-M7 instructions per NN10 inference at -O2); the network opts out. */
#if defined(__GNUC__) && !defined(__clang__)
#define SMA_NET_FUNCTION __attribute__((optimize("no-schedule-insns")))
#else
#define SMA_NET_FUNCTION
#endif
/* max / min that return the number when the other operand is NaN: one VMAXNM / VMINNM where the FPU has
 * them (ARMv8, and FPv5: on ARMv7E-M the double-precision FPU, the Cortex-M7's fpv5-d16), no compare and
 * no branch; elsewhere the same result from a comparison (no libm either way). */
#if defined(__GNUC__) && (defined(__ARM_FEATURE_NUMERIC_MAXMIN) || \
                          (defined(__ARM_ARCH_7EM__) && defined(__ARM_FP) && (__ARM_FP & 8)))
#define SMA_MAX(x, lo) __builtin_fmaxf((x), (lo))
#define SMA_MIN(x, hi) __builtin_fminf((x), (hi))
#else
#define SMA_MAX(x, lo) ((x) > (lo) ? (x) : (lo))
#define SMA_MIN(x, hi) ((x) < (hi) ? (x) : (hi))
#endif

""" + SIGMOIDS[sigmoid][0] + """SMA_INLINE float sma_relu(float x) { return SMA_MAX(x, 0.0f); }   /* NaN -> 0 */
"""


def _tables(net: SelfSensingNet, card: dict, sigmoid: str, wire_constants: bool = False) -> str:
    """Flash tables: the input clamp range, the weights (normalization folded in) and the filter taps."""
    spec = net.spec
    F = spec.n_inputs
    mean = np.asarray(card["normalization"]["mean"], dtype=np.float64)
    std = np.asarray(card["normalization"]["std"], dtype=np.float64)
    sources = {"R_ohm": 0, "P_W": 1}  # which filtered signal feeds each network input
    n_taps = int(card["filter"]["window_samples"])
    taps = half_gaussian_weights(n_taps, float(card["filter"]["sigma_samples"]))
    partial = np.cumsum(taps)  # weight sum over the samples that exist (segment start)
    return f"""static const float input_low[{F}] = {{ {_floats(mean - INPUT_CLAMP_STD * std)} }};
static const float input_high[{F}] = {{ {_floats(mean + INPUT_CLAMP_STD * std)} }};
static const int input_source[{F}] = {{ {", ".join(str(sources[n]) for n in spec.inputs)} }};   /* 0: R, 1: P */
{_weights(net, mean, std, SIGMOIDS[sigmoid][1], wire_constants)}
/* Half-Gaussian filter (seed eqs. 4-5): taps w_0 .. w_-{n_taps - 1} and their partial sums. */
{_array("filter_w", taps)}{_array("filter_wsum", partial)}"""


def _stream_functions(prefix: str, threshold_mA: float, wire_constants: bool = False) -> str:
    """``stream_init`` and ``stream_step``: R = v/i with the low-current hold, P = v i, the filter, the window
    (with ``wire_constants``: each input mapped gain * value + offset, the network given the stream's wire)."""
    P = prefix.upper()
    init_wire = f", const {prefix}_wire_t *wire" if wire_constants else ""
    copy_wire = "\n    s->wire = *wire;" if wire_constants else ""
    value = ("SMA_FMA(s->wire.input_gain[f], filtered[input_source[f]], s->wire.input_offset[f])"
             if wire_constants else "filtered[input_source[f]]")
    net_wire = "&s->wire, " if wire_constants else ""
    return f"""void {prefix}_stream_init({prefix}_stream_t *s{init_wire}) {{{copy_wire}
    for (int k = 0; k < 2 * {P}_FILTER_TAPS; ++k) {{ s->raw_R[k] = 0.0f; s->raw_P[k] = 0.0f; }}
    for (int k = 0; k < 2 * ({P}_SPAN_TICKS + 1); ++k)
        for (int f = 0; f < {P}_INPUTS; ++f) s->filt[k][f] = 0.0f;
    s->head_raw = 0u; s->head_filt = 0u; s->ticks = 0u; s->valid_ticks = 0u;
    s->last_R = 0.0f; s->last_P = 0.0f;
}}

float {prefix}_stream_step({prefix}_stream_t *s, float v_V, float i_mA, int *ready) {{
    /* R = v/i above the sensing threshold, else the last defined R (policy "hold"); P = v i. */
    int finite = SMA_FINITE(v_V) && SMA_FINITE(i_mA);
    if (finite && i_mA >= {threshold_mA!r}f) {{
        s->last_R = v_V / (i_mA * 1.0e-3f);
        if (s->valid_ticks == 0u) s->valid_ticks = 1u;
    }}
    if (finite) s->last_P = v_V * (i_mA * 1.0e-3f);
    /* raw rings, each sample stored twice so that the last taps are contiguous */
    unsigned h = s->head_raw;
    s->raw_R[h] = s->last_R; s->raw_R[h + {P}_FILTER_TAPS] = s->last_R;
    s->raw_P[h] = s->last_P; s->raw_P[h + {P}_FILTER_TAPS] = s->last_P;
    s->head_raw = (h + 1u == {P}_FILTER_TAPS) ? 0u : h + 1u;
    if (s->ticks < 0xFFFFFFF0u) s->ticks++;
    if (s->valid_ticks > 0u && s->valid_ticks < 0xFFFFFFF0u) s->valid_ticks++;
    unsigned newest = h + {P}_FILTER_TAPS;      /* index of this tick's sample in the doubled ring */
    float acc_R = 0.0f, acc_P = 0.0f;
    for (int k = 0; k < {P}_FILTER_TAPS; ++k) {{   /* samples that do not exist yet are 0 */
        acc_R += filter_w[k] * s->raw_R[newest - (unsigned)k];
        acc_P += filter_w[k] * s->raw_P[newest - (unsigned)k];
    }}
    unsigned have = s->ticks < {P}_FILTER_TAPS ? s->ticks : {P}_FILTER_TAPS;
    float inv_sum = 1.0f / filter_wsum[have - 1u];
    float filtered[2];
    filtered[0] = acc_R * inv_sum;
    filtered[1] = acc_P * inv_sum;
    /* window ring of filtered inputs, doubled as well */
    unsigned g = s->head_filt;
    for (int f = 0; f < {P}_INPUTS; ++f) {{
        float value = {value};
        if (!(value >= input_low[f])) value = input_low[f];
        if (value > input_high[f]) value = input_high[f];
        s->filt[g][f] = value;
        s->filt[g + {P}_SPAN_TICKS + 1u][f] = value;
    }}
    s->head_filt = (g + 1u == {P}_SPAN_TICKS + 1u) ? 0u : g + 1u;
    float window[{P}_WINDOW][{P}_INPUTS];
    unsigned oldest = g + 1u;                    /* = newest - span in the doubled ring */
    for (int t = 0; t < {P}_WINDOW; ++t)
        for (int f = 0; f < {P}_INPUTS; ++f) window[t][f] = s->filt[oldest + (unsigned)(t * {P}_LAG_TICKS)][f];
    int is_ready = s->ticks >= {P}_READY_TICKS && s->valid_ticks >= {P}_READY_TICKS;
    if (ready) *ready = is_ready;
    float y = {prefix}_net({net_wire}(const float (*)[{P}_INPUTS])window);
    return is_ready ? y : 0.0f;
}}
"""


def _host_conveniences(prefix: str, wire_constants: bool = False) -> str:
    """Batch calls for the host (tests, closed-loop simulation): one ctypes call for many windows or ticks."""
    P = prefix.upper()
    wire_arg = f"const {prefix}_wire_t *wire, " if wire_constants else ""
    return f"""void {prefix}_net_batch({wire_arg}const float *windows, int n, float *out) {{
    for (int k = 0; k < n; ++k)
        out[k] = {prefix}_net({"wire, " if wire_constants else ""}(const float (*)[{P}_INPUTS])(windows + (long)k * {P}_WINDOW * {P}_INPUTS));
}}

void {prefix}_stream_run({prefix}_stream_t *s, const float *v_V, const float *i_mA, int n, float *out, int *ready) {{
    for (int k = 0; k < n; ++k) out[k] = {prefix}_stream_step(s, v_V[k], i_mA[k], ready ? &ready[k] : 0);
}}

unsigned {prefix}_stream_size(void) {{ return (unsigned)sizeof({prefix}_stream_t); }}
"""


def generate_c(net: SelfSensingNet, card: dict, prefix: str, sigmoid: str = "rational",
               wire_constants: bool = False) -> dict[str, str]:
    """C sources for ``net`` with the window, filter, low-current policy and normalization of ``card``;
    ``sigmoid`` picks the activation's form (``SIGMOIDS``: the rational fit, or the exp-based one).

    ``wire_constants``: the shared multi-wire model (smasense.nets.shared). The caller passes a
    ``<prefix>_wire_t`` of per-wire constants to ``<prefix>_stream_init`` (and ``<prefix>_net``): each
    filtered input becomes gain * value + offset (1/R_cold, 1/P_scale and the calibration folded in), H1's
    bias and the output neuron (D_scale in mm folded in) are the wire's; one binary serves every calibrated
    wire."""
    if card["low_current"]["policy"] != "hold":
        raise ValueError("the C streaming front end implements the 'hold' low-current policy only")
    P = prefix.upper()
    wire_arg = f"const {prefix}_wire_t *wire, " if wire_constants else ""
    source = (f"/* {prefix}: generated by smasense from {net.spec.name} ({card['wire']}); see {prefix}.h. */\n"
              f"#include \"{prefix}.h\"\n\n"
              + _prelude(sigmoid) + "\n" + _tables(net, card, sigmoid, wire_constants)
              + f"SMA_NET_FUNCTION float {prefix}_net({wire_arg}const float window[{P}_WINDOW][{P}_INPUTS]) {{\n"
              + _network_body(net, SIGMOIDS[sigmoid][1][0], wire_constants) + "}\n\n"
              + _stream_functions(prefix, float(card["low_current"]["threshold_mA"]), wire_constants) + "\n"
              + _host_conveniences(prefix, wire_constants))
    return {f"{prefix}.h": _header(net, card, prefix, wire_constants), f"{prefix}.c": source}
