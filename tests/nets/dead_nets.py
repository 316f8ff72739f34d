"""Models that learned nothing, made from trained ones: what the stages' verdicts must catch."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch


def window_targets(processed_wire: Path, split: str) -> np.ndarray:
    t = pq.read_table(Path(processed_wire) / f"{split}.parquet", columns=["d_mm", "window_end"])
    return t.column("d_mm").to_numpy()[t.column("window_end").to_numpy(zero_copy_only=False)]


def kill_output(state: dict, output_mm: float = 0.0) -> dict:
    """The output layer's weights 0: the network predicts ``output_mm`` everywhere (0: the ReLU output dead,
    its bias below 0)."""
    state = dict(state)
    state["out.weight"] = torch.zeros_like(state["out.weight"])
    state["out.bias"] = torch.full_like(state["out.bias"], output_mm if output_mm > 0 else -1.0)
    return state


def make_dead(model_dir: Path, processed_wire: Path) -> None:
    """Replace the saved weights of ``model_dir`` by a dead network, and its card's figures by the dead
    network's (the RMS of the targets, computed here independently): an honest card of a failed model."""
    torch.save(kill_output(torch.load(model_dir / "model.pt", weights_only=True)), model_dir / "model.pt")
    card_path = model_dir / "model_card.json"
    card = json.loads(card_path.read_text())
    for split in ("val", "test"):
        card["metrics"][f"{split}_rmse_mm"] = float(np.sqrt(np.mean(window_targets(processed_wire, split) ** 2)))
    card_path.write_text(json.dumps(card))


def make_dead_few_shot(ckpt: Path, output_mm: float) -> None:
    """A few-shot model's checkpoint (``best.ckpt``, the training module's state) made constant."""
    saved = torch.load(ckpt, weights_only=True)
    state = {k.removeprefix("net."): v for k, v in saved["state_dict"].items()}
    saved["state_dict"] = {f"net.{k}": v for k, v in kill_output(state, output_mm).items()}
    torch.save(saved, ckpt)
