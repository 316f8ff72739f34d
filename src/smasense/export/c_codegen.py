"""Dependency-free C99 for a trained self-sensing network and its streaming front end.

``generate_c(net, card, prefix)`` returns ``{"<prefix>.h": ..., "<prefix>.c": ...}``:

- ``float <prefix>_net(const float window[W][F])``: the network on a window in physical units (R [Ω],
  P [W], oldest first), normalization inside; returns D [mm];
- ``<prefix>_stream_init`` / ``float <prefix>_stream_step(state, v_V, i_mA, &ready)``: what the
  microcontroller runs once per 1 ms tick: R = v/i with the low-current hold, P = v i, the causal
  half-Gaussian filter, the window ring buffer, then the network.

Weights are ``static const`` (flash), state is the caller's struct (no malloc, no globals), loops have
fixed bounds (no data-dependent loops), and no input (NaN, Inf, zero or negative current, out of
range) can produce a NaN or Inf output. Not even ``math.h`` is needed: exp is a Cephes-style
polynomial with range reduction, accurate to ~1 ulp.
"""

from __future__ import annotations

import numpy as np
import torch

from smasense.features.filter import half_gaussian_weights
from smasense.nets.architectures import SelfSensingNet
from smasense.nets.layers import Dense, Elman

INPUT_CLAMP_STD = 10.0  # streaming inputs are clamped to the training mean +- 10 standard deviations


def _floats(values) -> str:
    flat = np.asarray(values, dtype=np.float32).ravel()
    items = [f"{float(v)!r}f" if np.isfinite(v) else "0.0f" for v in flat]
    return ",\n    ".join(", ".join(items[i:i + 6]) for i in range(0, len(items), 6))


def _array(name: str, values: np.ndarray) -> str:
    """A ``static const float`` array of one or two dimensions (rows in their own braces)."""
    a = np.asarray(values, dtype=np.float32)
    dims = "".join(f"[{d}]" for d in a.shape)
    if a.ndim == 1:
        return f"static const float {name}{dims} = {{\n    {_floats(a)}\n}};\n"
    rows = ",\n    ".join("{ " + _floats(row).replace("\n    ", "\n      ") + " }" for row in a)
    return f"static const float {name}{dims} = {{\n    {rows}\n}};\n"


def _dense_code(name: str, layer: Dense, n_in: int, src: str, dst: str) -> str:
    act = "sma_sigmoid" if layer.activation == "sigmoid" else "sma_relu"
    n_out = layer.linear.out_features
    return f"""    for (int o = 0; o < {n_out}; ++o) {{
        float acc = {name}_b[o];
        for (int k = 0; k < {n_in}; ++k) acc += {name}_W[o][k] * {src}[k];
        {dst}[o] = {act}(acc);
    }}
"""


def _weights(prefix: str, net: SelfSensingNet) -> tuple[str, list[tuple[str, torch.nn.Module]]]:
    layers = [("h1", net.h1)] + ([("h2", net.h2)] if net.h2 is not None else [])
    out = []
    for name, layer in layers:
        lin = layer.input if isinstance(layer, Elman) else layer.linear
        out.append(_array(f"{name}_W", lin.weight.detach().numpy()))
        out.append(_array(f"{name}_b", lin.bias.detach().numpy()))
        if isinstance(layer, Elman):
            out.append(_array(f"{name}_U", layer.recurrent.weight.detach().numpy()))
    out.append(_array("out_W", net.out.weight.detach().numpy()[0]))
    out.append(f"static const float out_b = {float(net.out.bias.detach()[0])!r}f;\n")
    return "".join(out), layers


def _network_body(net: SelfSensingNet) -> str:
    spec = net.spec
    W, F, H1 = spec.window_samples, spec.n_inputs, spec.h1_units
    code = [f"    float x[{W}][{F}];\n",
            f"    for (int t = 0; t < {W}; ++t)\n        for (int f = 0; f < {F}; ++f)\n"
            f"            x[t][f] = (window[t][f] - norm_mean[f]) * norm_inv_std[f];\n"]
    if spec.h1_kind == "simple":
        code.append(f"    float h1[{H1}];\n" + _dense_code("h1", net.h1, F, f"x[{W - 1}]", "h1"))
    elif spec.h1_kind == "flat":
        code.append(f"    const float *xf = &x[0][0];\n    float h1[{H1}];\n" + _dense_code("h1", net.h1, W * F, "xf", "h1"))
    else:
        seq = spec.h2_units and spec.h2_kind == "recurrent"
        code.append(f"""    float h1[{H1}];
    float h1_prev[{H1}];
{"    float h1_seq[" + str(W) + "][" + str(H1) + "];" if seq else ""}
    for (int o = 0; o < {H1}; ++o) {{   /* t = 0: h_0 = 0, U h_0 vanishes */
        float acc = h1_b[o];
        for (int k = 0; k < {F}; ++k) acc += h1_W[o][k] * x[0][k];
        h1[o] = sma_sigmoid(acc);
    }}
{"    for (int o = 0; o < " + str(H1) + "; ++o) h1_seq[0][o] = h1[o];" if seq else ""}
    for (int t = 1; t < {W}; ++t) {{
        for (int o = 0; o < {H1}; ++o) h1_prev[o] = h1[o];
        for (int o = 0; o < {H1}; ++o) {{
            float acc = h1_b[o];
            for (int k = 0; k < {F}; ++k) acc += h1_W[o][k] * x[t][k];
            for (int k = 0; k < {H1}; ++k) acc += h1_U[o][k] * h1_prev[k];
            h1[o] = sma_sigmoid(acc);
        }}
{"        for (int o = 0; o < " + str(H1) + "; ++o) h1_seq[t][o] = h1[o];" if seq else ""}
    }}
""")
    last, last_n = "h1", H1
    if spec.h2_units:
        H2 = spec.h2_units
        if spec.h2_kind == "simple":
            code.append(f"    float h2[{H2}];\n" + _dense_code("h2", net.h2, H1, "h1", "h2"))
        else:
            code.append(f"""    float h2[{H2}];
    float h2_prev[{H2}];
    for (int o = 0; o < {H2}; ++o) {{
        float acc = h2_b[o];
        for (int k = 0; k < {H1}; ++k) acc += h2_W[o][k] * h1_seq[0][k];
        h2[o] = sma_relu(acc);
    }}
    for (int t = 1; t < {W}; ++t) {{
        for (int o = 0; o < {H2}; ++o) h2_prev[o] = h2[o];
        for (int o = 0; o < {H2}; ++o) {{
            float acc = h2_b[o];
            for (int k = 0; k < {H1}; ++k) acc += h2_W[o][k] * h1_seq[t][k];
            for (int k = 0; k < {H2}; ++k) acc += h2_U[o][k] * h2_prev[k];
            h2[o] = sma_relu(acc);
        }}
    }}
""")
        last, last_n = "h2", H2
    code.append(f"""    float y = out_b;
    for (int k = 0; k < {last_n}; ++k) y += out_W[k] * {last}[k];
    return sma_relu(y);
""")
    return "".join(code)


def generate_c(net: SelfSensingNet, card: dict, prefix: str) -> dict[str, str]:
    """C sources for ``net`` with the window, filter, low-current policy and normalization of ``card``."""
    spec = net.spec
    W, F = spec.window_samples, spec.n_inputs
    lag = int(card["window"]["lag_samples"])
    span = (W - 1) * lag
    n_taps = int(card["filter"]["window_samples"])
    taps = half_gaussian_weights(n_taps, float(card["filter"]["sigma_samples"]))
    partial = np.cumsum(taps)  # weight sum over the samples that exist (segment start)
    mean = np.asarray(card["normalization"]["mean"], dtype=np.float64)
    std = np.asarray(card["normalization"]["std"], dtype=np.float64)
    inputs = list(spec.inputs)
    threshold = float(card["low_current"]["threshold_mA"])
    if card["low_current"]["policy"] != "hold":
        raise ValueError("the C streaming front end implements the 'hold' low-current policy only")
    P = prefix.upper()
    weights, _ = _weights(prefix, net)
    sources = {"R_ohm": 0, "P_W": 1}  # which filtered signal feeds each network input
    header = f"""/* {prefix}: self-sensing network {spec.name} for wire {card['wire']} (generated by smasense; do not edit).
 * Inputs: window of {W} samples {lag} ticks apart, oldest first, of {', '.join(inputs)} (physical units).
 * Output: displacement estimate in mm. C99, no dynamic memory, no global state, no libm. */
#ifndef {P}_H
#define {P}_H

#define {P}_WINDOW {W}
#define {P}_INPUTS {F}
#define {P}_LAG_TICKS {lag}
#define {P}_SPAN_TICKS {span}
#define {P}_FILTER_TAPS {n_taps}
#define {P}_READY_TICKS {span + n_taps + 1}   /* as the Python pipeline: window past the filter warm-up */

/* The network alone: window[t][f] in physical units, normalization inside. */
float {prefix}_net(const float window[{P}_WINDOW][{P}_INPUTS]);

/* Streaming: one raw (v, i) sample per 1 ms tick. */
typedef struct {{
    float raw_R[2 * {P}_FILTER_TAPS];          /* doubled rings: a window is one contiguous read */
    float raw_P[2 * {P}_FILTER_TAPS];
    float filt[2 * ({P}_SPAN_TICKS + 1)][{P}_INPUTS];
    unsigned head_raw, head_filt;
    unsigned ticks;                            /* ticks seen, saturating */
    unsigned valid_ticks;                      /* ticks since the first sample with a defined R */
    float last_R, last_P;
}} {prefix}_stream_t;

void {prefix}_stream_init({prefix}_stream_t *s);
/* Returns the estimate [mm] (0 until *ready: {P}_READY_TICKS ticks of history). Never NaN or Inf. */
float {prefix}_stream_step({prefix}_stream_t *s, float v_V, float i_mA, int *ready);

#endif
"""
    source = f"""/* {prefix}: generated by smasense from {spec.name} ({card['wire']}); see {prefix}.h. */
#include "{prefix}.h"

#define SMA_FINITE(x) (((x) - (x)) == 0.0f)   /* false for NaN and +-Inf */

/* exp(x) for float: Cody-Waite range reduction and the Cephes expf polynomial (~1 ulp); saturates
 * instead of overflowing, and maps NaN to exp(-87). */
static float sma_expf(float x) {{
    if (!(x > -87.0f)) x = -87.0f;
    if (x > 88.0f) x = 88.0f;
    float fn = x * 1.44269504088896341f;
    int n = (int)(fn + (fn >= 0.0f ? 0.5f : -0.5f));
    float r = x - (float)n * 0.693359375f;
    r = r - (float)n * -2.12194440e-4f;
    float r2 = r * r;
    float p = 1.9875691500e-4f;
    p = p * r + 1.3981999507e-3f;
    p = p * r + 8.3334519073e-3f;
    p = p * r + 4.1665795894e-2f;
    p = p * r + 1.6666665459e-1f;
    p = p * r + 5.0000001201e-1f;
    p = p * r2 + r + 1.0f;
    union {{ float f; unsigned int u; }} scale;
    scale.u = (unsigned int)(n + 127) << 23;
    return p * scale.f;
}}

static float sma_sigmoid(float x) {{ return 1.0f / (1.0f + sma_expf(-x)); }}
static float sma_relu(float x) {{ return x > 0.0f ? x : 0.0f; }}   /* NaN -> 0 */

static const float norm_mean[{F}] = {{ {_floats(mean)} }};
static const float norm_inv_std[{F}] = {{ {_floats(1.0 / std)} }};
static const float input_low[{F}] = {{ {_floats(mean - INPUT_CLAMP_STD * std)} }};
static const float input_high[{F}] = {{ {_floats(mean + INPUT_CLAMP_STD * std)} }};
static const int input_source[{F}] = {{ {", ".join(str(sources[n]) for n in inputs)} }};   /* 0: R, 1: P */
{weights}
/* Half-Gaussian filter (seed eqs. 4-5): taps w_0 .. w_-{n_taps - 1} and their partial sums. */
{_array("filter_w", taps)}{_array("filter_wsum", partial)}
float {prefix}_net(const float window[{P}_WINDOW][{P}_INPUTS]) {{
{_network_body(net)}}}

void {prefix}_stream_init({prefix}_stream_t *s) {{
    for (int k = 0; k < 2 * {P}_FILTER_TAPS; ++k) {{ s->raw_R[k] = 0.0f; s->raw_P[k] = 0.0f; }}
    for (int k = 0; k < 2 * ({P}_SPAN_TICKS + 1); ++k)
        for (int f = 0; f < {P}_INPUTS; ++f) s->filt[k][f] = 0.0f;
    s->head_raw = 0u; s->head_filt = 0u; s->ticks = 0u; s->valid_ticks = 0u;
    s->last_R = 0.0f; s->last_P = 0.0f;
}}

float {prefix}_stream_step({prefix}_stream_t *s, float v_V, float i_mA, int *ready) {{
    /* R = v/i above the sensing threshold, else the last defined R (policy "hold"); P = v i. */
    int finite = SMA_FINITE(v_V) && SMA_FINITE(i_mA);
    if (finite && i_mA >= {threshold!r}f) {{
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
        float value = filtered[input_source[f]];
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
    float y = {prefix}_net((const float (*)[{P}_INPUTS])window);
    return is_ready ? y : 0.0f;
}}
"""
    return {f"{prefix}.h": header, f"{prefix}.c": source}
