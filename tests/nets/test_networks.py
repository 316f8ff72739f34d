"""Layers and architectures of Table 1: the recurrent cell's gradients, shapes, cost counts, ONNX parity."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from smasense.errors import ConfigError
from smasense.export.onnx_export import NormalizedNet, export_onnx, onnx_session
from smasense.features.normalization import Normalization
from smasense.nets.architectures import ArchSpec, SelfSensingNet, cost, count_parameters
from smasense.nets.layers import Elman
from smasense.paths import conf_dir

MODELS = sorted(p.stem for p in (conf_dir() / "model").glob("*.yaml"))


def arch(name):
    return ArchSpec.from_config(OmegaConf.load(conf_dir() / "model" / f"{name}.yaml"))


def test_table1_is_complete():
    assert MODELS == [f"nn{k:02d}" for k in range(1, 12)] + ["nn_ff"]


@pytest.mark.parametrize("activation", ["sigmoid", "relu"])
def test_elman_gradients_match_finite_differences(activation):
    torch.manual_seed(0)
    cell = Elman(2, 5, activation).double()
    x = torch.randn(3, 10, 2, dtype=torch.double, requires_grad=True)
    if activation == "relu":  # keep away from the kink, where finite differences are meaningless
        with torch.no_grad():
            cell.input.bias.fill_(2.0)
    params = tuple(cell.parameters())
    assert torch.autograd.gradcheck(lambda x, *p: torch.func.functional_call(
        cell, dict(zip([n for n, _ in cell.named_parameters()], p)), (x,)), (x, *params), eps=1e-6, atol=1e-5)


def test_elman_is_the_written_recurrence():
    torch.manual_seed(1)
    cell = Elman(2, 4, "sigmoid")
    x = torch.randn(1, 10, 2)
    W, b, U = cell.input.weight, cell.input.bias, cell.recurrent.weight
    h = torch.zeros(4)
    for t in range(10):
        h = torch.sigmoid(W @ x[0, t] + U @ h + b)
    torch.testing.assert_close(cell(x)[0, -1], h)


@pytest.mark.parametrize("name", MODELS)
def test_shapes_parameters_and_cost(name):
    spec = arch(name)
    net = SelfSensingNet(spec)
    y = net(torch.randn(7, 10, spec.n_inputs))
    assert y.shape == (7,) and torch.all(y >= 0)
    assert count_parameters(net) == cost(spec)["parameters"]


def test_simple_networks_see_only_the_current_sample_and_recurrent_ones_the_window():
    torch.manual_seed(0)
    x = torch.randn(4, 10, 2)
    y = x.clone()
    y[:, :-1] += 1.0  # change the history, not the present sample
    simple, recurrent = SelfSensingNet(arch("nn08")), SelfSensingNet(arch("nn10"))
    torch.testing.assert_close(simple(x), simple(y))
    assert not torch.allclose(recurrent(x), recurrent(y))


def test_nn10_cost_by_hand():
    # H1: 10 steps x 2 inputs x 16 + 9 steps x 16 x 16 recurrent; H2: 16 x 8; output 8
    assert cost(arch("nn10"))["macs"] == 10 * 2 * 16 + 9 * 16 * 16 + 16 * 8 + 8
    assert cost(arch("nn10"))["parameters"] == (2 * 16 + 16 * 16 + 16) + (16 * 8 + 8) + (8 + 1)


def test_bad_architecture_configs():
    with pytest.raises(ConfigError, match="h1.kind must be one of"):
        ArchSpec.from_config(OmegaConf.create({"name": "x", "inputs": ["R_ohm"], "h1": {"units": 4, "kind": "lstm"}}))
    with pytest.raises(ConfigError, match="recurrent H2 needs a recurrent H1"):
        ArchSpec.from_config(OmegaConf.create({"name": "x", "inputs": ["R_ohm"], "h1": {"units": 4, "kind": "simple"},
                                               "h2": {"units": 2, "kind": "recurrent"}}))


@pytest.mark.parametrize("name", ["nn05", "nn11", "nn_ff"])
def test_onnx_export_matches_torch_with_normalization_inside(tmp_path, name):
    spec = arch(name)
    torch.manual_seed(0)
    net = SelfSensingNet(spec).eval()
    norm = Normalization(("R_ohm", "P_W")[:spec.n_inputs], (105.0, 0.25)[:spec.n_inputs], (6.0, 0.18)[:spec.n_inputs])
    path = export_onnx(net, norm, 10, tmp_path / "m.onnx")
    rng = np.random.default_rng(0)
    x = np.stack([rng.normal(105, 6, (33, 10)), rng.uniform(0, 0.7, (33, 10))], axis=-1)[..., :spec.n_inputs]
    x = x.astype(np.float32)
    ort_out = onnx_session(path).run(None, {"window": x})[0]
    with torch.no_grad():
        torch_out = NormalizedNet(net, norm)(torch.from_numpy(x)).numpy()
    assert ort_out.shape == (33,)
    np.testing.assert_allclose(ort_out, torch_out, atol=1e-5)
