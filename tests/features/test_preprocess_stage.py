"""The preprocess stage and the training dataset built on its outputs."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
import pyarrow.parquet as pq
import pytest
import torch

from smasense.features.dataset import WindowDataset, window_loader
from smasense.features.preprocess import load_spec


def test_normalization_comes_from_training_runs_only(smoke_data):
    root, _ = smoke_data
    d = root / "data" / "processed" / "type1"
    spec = load_spec(d)
    train = pq.read_table(d / "train.parquet")
    for k, name in enumerate(spec["normalization"]["names"]):
        col = train.column(name).to_numpy()
        col = col[np.isfinite(col)]
        assert spec["normalization"]["mean"][k] == pytest.approx(col.mean(), rel=1e-12)
        assert spec["normalization"]["std"][k] == pytest.approx(col.std(), rel=1e-12)
    assert set(np.unique(train.column("run_id").to_pylist())) == {"type1_train"}


def _scale_voltage(path, factor):
    """Rewrite one interim run with its voltage scaled (so its R scales), keeping its run card."""
    table = pq.read_table(path)
    k = table.schema.get_field_index("v_V")
    table = table.set_column(k, table.schema.field(k), pa.compute.multiply(table.column(k), factor))
    pq.write_table(table.replace_schema_metadata(pq.read_table(path).schema.metadata), path)


@pytest.mark.parametrize("wire", ["type1", "type2"])
def test_normalization_moves_with_the_training_run_and_ignores_the_others(smoke_data, tmp_path, wire):
    """Counterfactual: scaling the validation and test runs' R leaves every wire's normalization unchanged;
    scaling the training run's R scales it (mean and std), wire by wire."""
    import shutil

    from smasense.config import compose_config
    from smasense.features.preprocess import FeatureSettings, process_wire

    root, common = smoke_data
    settings = FeatureSettings.from_config(compose_config("preprocess", common).features)
    original = load_spec(root / "data" / "processed" / wire)["normalization"]
    interim = tmp_path / "interim" / wire
    shutil.copytree(root / "data" / "interim" / wire, interim)
    for split in ("val", "test"):
        _scale_voltage(interim / f"{wire}_{split}.parquet", 1.5)
    held_out_changed = process_wire(interim, tmp_path / "a", settings)["normalization"]
    assert held_out_changed == original
    _scale_voltage(interim / f"{wire}_train.parquet", 2.0)
    train_changed = process_wire(interim, tmp_path / "b", settings)["normalization"]
    k = train_changed["names"].index("R_ohm")
    assert train_changed["mean"][k] == pytest.approx(2.0 * original["mean"][k], rel=1e-6)
    assert train_changed["std"][k] == pytest.approx(2.0 * original["std"][k], rel=1e-6)


def test_splits_are_by_run_and_windows_stay_inside_runs(smoke_data):
    root, _ = smoke_data
    d = root / "data" / "processed" / "type2"
    spec = load_spec(d)
    assert spec["counts"]["train"]["runs"] == ["type2_train"] and spec["counts"]["val"]["runs"] == ["type2_val"]
    table = pq.read_table(d / "val.parquet")
    seg = table.column("segment").to_numpy()
    ends = np.flatnonzero(table.column("window_end").to_numpy(zero_copy_only=False))
    assert len(ends) == spec["counts"]["val"]["windows"] > 0
    assert np.all(seg[ends - 900] == seg[ends])
    assert ends.min() >= 900 + spec["filter"]["window_samples"]


def test_dataset_batches_equal_the_processed_samples(smoke_data):
    root, _ = smoke_data
    d = root / "data" / "processed" / "type1"
    spec = load_spec(d)
    ds = WindowDataset.from_processed(d, "val", inputs=("R_ohm", "P_W"))
    table = pq.read_table(d / "val.parquet")
    R, P, D = (table.column(c).to_numpy() for c in ("R_ohm", "P_W", "d_mm"))
    ends = np.flatnonzero(table.column("window_end").to_numpy(zero_copy_only=False))
    (mR, mP), (sR, sP) = spec["normalization"]["mean"], spec["normalization"]["std"]
    rng = np.random.default_rng(0)
    for k in rng.integers(0, len(ds), 20):
        x, y = ds[int(k)]
        t = ends[k]
        lags = t - np.arange(900, -1, -100)
        np.testing.assert_allclose(x[:, 0].numpy(), (R[lags] - mR) / sR, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(x[:, 1].numpy(), (P[lags] - mP) / sP, rtol=1e-5, atol=1e-5)
        assert y.item() == pytest.approx(D[t], abs=1e-6)
    r_only = WindowDataset.from_processed(d, "val", inputs=("R_ohm",))
    assert r_only[0][0].shape == (10, 1)


def test_window_loader_yields_whole_batches(smoke_data):
    root, _ = smoke_data
    ds = WindowDataset.from_processed(root / "data" / "processed" / "type1", "train")
    loader = window_loader(ds, batch_size=256, shuffle=True, seed=3)
    x, y = next(iter(loader))
    assert x.shape == (256, 10, 2) and x.dtype == torch.float32 and y.shape == (256,)
    x2, _ = next(iter(window_loader(ds, batch_size=256, shuffle=True, seed=3)))
    assert torch.equal(x, x2)  # seeded
    assert sum(len(b[1]) for b in window_loader(ds, 4096, shuffle=False)) == len(ds)


def test_unknown_input_is_rejected(smoke_data):
    from smasense.errors import SmasenseError

    root, _ = smoke_data
    with pytest.raises(SmasenseError, match="unknown input"):
        WindowDataset.from_processed(root / "data" / "processed" / "type1", "train", inputs=("T_C",))


def test_wires_in_parallel_write_what_one_after_another_writes(smoke_data, tmp_path):
    """preprocess.n_jobs: the wires processed side by side (the pipeline's default, 2) give the same processed
    files, byte for byte, and the same report as one after another; each wire's report entry is its own."""
    import json
    import shutil

    from smasense.config import compose_config
    from smasense.features.preprocess import run_stage

    root, common = smoke_data
    reports = {}
    for n_jobs in (1, 2):
        out = tmp_path / f"jobs{n_jobs}"
        shutil.copytree(root / "data" / "interim", out / "data" / "interim")
        overrides = [o for o in common if not o.startswith("paths.root=")]
        reports[n_jobs] = run_stage(compose_config("preprocess", [f"paths.root={out}", f"preprocess.n_jobs={n_jobs}",
                                                                  *overrides]))
    one, two = (tmp_path / f"jobs{n}" / "data" / "processed" for n in (1, 2))
    files = sorted(p.relative_to(one) for p in one.rglob("*") if p.is_file())
    assert files and files == sorted(p.relative_to(two) for p in two.rglob("*") if p.is_file())
    assert all((one / f).read_bytes() == (two / f).read_bytes() for f in files)
    assert reports[1] == reports[2] and sorted(reports[2]) == ["type1", "type2"]
    assert reports[2]["type1"]["counts"] != reports[2]["type2"]["counts"]
    assert json.loads((tmp_path / "jobs2" / "reports" / "preprocess.json").read_text()) == reports[2]
