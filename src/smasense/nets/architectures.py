"""The self-sensing networks of the seed's Table 1, built from one description.

Input: a window ``(batch, 10, n_inputs)`` of normalized R (and P), oldest sample first.

- H1: sigmoid neurons. *simple*: they see the current sample only (the window's last row);
  *recurrent*: an Elman layer runs over the whole window. *flat* (an extra row beyond the paper): simple
  neurons that see the whole window flattened.
- H2 (optional): ReLU neurons, simple (on H1's last output) or recurrent (over H1's sequence; NN11).
- Output: one ReLU neuron, the displacement in mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from smasense.errors import ConfigError
from smasense.nets.layers import Dense, Elman

LAYER_KINDS = ("simple", "recurrent", "flat")


@dataclass(frozen=True)
class ArchSpec:
    """One row of Table 1 (names and units as in the paper)."""

    name: str
    inputs: tuple[str, ...]
    h1_units: int
    h1_kind: str
    h2_units: int = 0
    h2_kind: str = "simple"
    window_samples: int = 10

    @classmethod
    def from_config(cls, cfg, window_samples: int = 10) -> "ArchSpec":
        where = f"model {cfg.get('name', '?')}"
        try:
            spec = cls(name=str(cfg.name), inputs=tuple(cfg.inputs), h1_units=int(cfg.h1.units),
                       h1_kind=str(cfg.h1.kind), h2_units=int(cfg.h2.units) if cfg.get("h2") else 0,
                       h2_kind=str(cfg.h2.kind) if cfg.get("h2") else "simple", window_samples=window_samples)
        except (AttributeError, KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{where}: needs name, inputs, h1.units, h1.kind (and optionally h2): {exc}")
        if spec.h1_kind not in LAYER_KINDS:
            raise ConfigError(f"{where}: h1.kind must be one of {', '.join(LAYER_KINDS)}, got {spec.h1_kind!r}")
        if spec.h2_kind not in ("simple", "recurrent"):
            raise ConfigError(f"{where}: h2.kind must be simple or recurrent, got {spec.h2_kind!r}")
        if spec.h2_units and spec.h2_kind == "recurrent" and spec.h1_kind != "recurrent":
            raise ConfigError(f"{where}: a recurrent H2 needs a recurrent H1 (it runs over H1's sequence)")
        if spec.h1_units < 1 or spec.h2_units < 0 or not spec.inputs:
            raise ConfigError(f"{where}: h1.units >= 1, h2.units >= 0 and at least one input are required")
        return spec

    @property
    def n_inputs(self) -> int:
        return len(self.inputs)

    @property
    def last_hidden_units(self) -> int:
        """The width of the layer the output neuron reads (H2 if there is one, else H1)."""
        return self.h2_units or self.h1_units

    def describe(self) -> dict:
        return {"inputs": list(self.inputs), "h1": f"{self.h1_units} ({self.h1_kind})",
                "h2": f"{self.h2_units} ({self.h2_kind})" if self.h2_units else "-"}


class SelfSensingNet(nn.Module):
    def __init__(self, spec: ArchSpec, output_bias_mm: float = 1.0):
        super().__init__()
        self.spec = spec
        n_h1_in = spec.n_inputs * spec.window_samples if spec.h1_kind == "flat" else spec.n_inputs
        self.h1 = Elman(n_h1_in, spec.h1_units, "sigmoid") if spec.h1_kind == "recurrent" \
            else Dense(n_h1_in, spec.h1_units, "sigmoid")
        self.h2 = None
        last = spec.h1_units
        if spec.h2_units:
            self.h2 = Elman(last, spec.h2_units, "relu") if spec.h2_kind == "recurrent" \
                else Dense(last, spec.h2_units, "relu")
            last = spec.h2_units
        self.out = nn.Linear(last, 1)
        with torch.no_grad():  # start inside the displacement range: a ReLU output must not start dead
            self.out.bias.fill_(output_bias_mm)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """``(batch, window, inputs)`` -> ``(batch,)`` displacement in mm."""
        return torch.relu(self.out(self.hidden(x))).squeeze(-1)

    def hidden(self, x: torch.Tensor) -> torch.Tensor:
        """``(batch, window, inputs)`` -> the last hidden layer's output ``(batch, units)``: what ``out`` reads."""
        kind = self.spec.h1_kind
        if kind == "flat":
            h = self.h1(x.reshape(x.shape[0], -1))
        elif kind == "simple":
            h = self.h1(x[:, -1])
        else:  # the whole sequence only where a recurrent H2 runs over it
            h = self.h1(x, sequence=self.h2 is not None and self.spec.h2_kind == "recurrent")
        if self.h2 is not None:
            h = self.h2(h, sequence=False) if self.spec.h2_kind == "recurrent" else self.h2(h)
        return h


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def cost(spec: ArchSpec) -> dict:
    """Parameters, multiply-accumulates and activation evaluations of one inference (one window)."""
    T, F, H1, H2 = spec.window_samples, spec.n_inputs, spec.h1_units, spec.h2_units
    if spec.h1_kind == "simple":
        macs, params, sigmoids = F * H1, F * H1 + H1, H1
    elif spec.h1_kind == "flat":
        macs, params, sigmoids = T * F * H1, T * F * H1 + H1, H1
    else:
        macs, params, sigmoids = T * F * H1 + (T - 1) * H1 * H1, F * H1 + H1 * H1 + H1, T * H1  # h_0 = 0
    relus = 0
    last = H1
    if H2:
        if spec.h2_kind == "recurrent":
            macs += T * H1 * H2 + (T - 1) * H2 * H2
            params += H1 * H2 + H2 * H2 + H2
            relus += T * H2
        else:
            macs += H1 * H2
            params += H1 * H2 + H2
            relus += H2
        last = H2
    macs += last
    params += last + 1
    return {"parameters": params, "macs": macs, "sigmoids": sigmoids, "relus": relus + 1}
