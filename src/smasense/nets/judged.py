"""A network's verdict is taken on its saved weights, not on its model card.

A verdict is worth only what it judges: the weights the next stage loads, re-evaluated here, not a figure
copied from a model card (which a stale or hand-edited card, or other weights, could hold). The stages that
judge networks (table1, crosswire, aggregate, calibrate) measure the judged split's RMSE with :func:`reevaluated_rmse_mm` and stop
where the card disagrees.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from smasense.errors import SmasenseError
from smasense.features.dataset import WindowDataset
from smasense.features.normalization import Normalization
from smasense.nets import baselines as bl
from smasense.nets.baselines import ds_targets
from smasense.nets.train import predict, rmse

CARD_RTOL = 1e-4  # the re-evaluation repeats the card's float32 forward pass: only summation order differs


class CardMismatchError(SmasenseError):
    """A model's saved weights do not reproduce the figures its card reports."""


def split_predictions(net, processed_wire, split: str, inputs: tuple[str, ...], norm) -> tuple[np.ndarray, np.ndarray]:
    """A network's predictions [mm] on a split of a processed wire (inputs normalized by ``norm``) and the
    targets they are scored against."""
    ds = WindowDataset.from_processed(processed_wire, split, inputs, normalization=norm)
    return np.asarray(predict(net, ds)), ds_targets(ds)


def model_rmse_mm(net, processed_wire, split: str, inputs: tuple[str, ...], norm) -> float:
    """RMSE [mm] of a network on a split of a processed wire, its inputs normalized by ``norm``."""
    return rmse(*split_predictions(net, processed_wire, split, inputs, norm))


def zero_share(predictions: np.ndarray) -> float:
    """The share of windows on which a network output exactly 0: near 1, its ReLU output is dead on these inputs
    (a model used unchanged on another wire: its RMSE is then the RMS of that wire's targets)."""
    return float(np.mean(np.asarray(predictions) == 0.0))


def zero_output_share(net, processed_wire, split: str, inputs: tuple[str, ...], norm) -> float:
    """:func:`zero_share` of a network on a split of a processed wire."""
    return zero_share(split_predictions(net, processed_wire, split, inputs, norm)[0])


def reevaluated_rmse_mm(what: str, net, processed_wire, split: str, inputs: tuple[str, ...], norm,
                        claimed_mm: float | None) -> float:
    """The network's RMSE on ``split``, measured now; a :class:`CardMismatchError` where ``claimed_mm`` (what
    its card or training run reported) disagrees: the saved weights are not the model that was reported."""
    measured = model_rmse_mm(net, processed_wire, split, inputs, norm)
    if claimed_mm is not None and not np.isclose(measured, float(claimed_mm), rtol=CARD_RTOL, atol=1e-9):
        raise CardMismatchError(f"{what}: its saved weights give a {split} RMSE of {measured:.6f} mm, its card says "
                                f"{float(claimed_mm):.6f} mm (a stale or edited card, or other weights): retrain it")
    return measured


def wire_baselines(processed_wire: Path, model_dir: Path, net, card: dict, b) -> dict:
    """The wire's baselines (fitted on its training split, normalized as its model) on every split, and the
    verdict on its saved model (``net`` from ``model_dir``), re-evaluated on the judged split (an error where
    its card disagrees)."""
    inputs = tuple(card["architecture"]["inputs"])
    splits = {s: WindowDataset.from_processed(processed_wire, s, inputs) for s in ("train", "val", "test")}
    scores = bl.score(bl.window_baselines(splits["train"]), splits)
    split = bl.judge_split(b)
    model_mm = reevaluated_rmse_mm(str(model_dir), net, processed_wire, split, inputs,
                                 Normalization.from_dict(card["normalization"]), card["metrics"].get(f"{split}_rmse_mm"))
    return {"baselines_rmse_mm": scores, "judged_on": split, "judged_rmse_mm": model_mm,
            "verdict": bl.verdict(model_mm, {k: v[split] for k, v in scores.items()}, float(b.min_improvement))}
