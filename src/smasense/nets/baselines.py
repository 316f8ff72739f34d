"""Trivial predictors every trained model is scored beside, and the verdict on a model that does not beat them.

A network that learned nothing still prints a plausible RMSE: a ReLU output stuck at 0 scores the RMS of the
targets, a network stuck at a constant scores their standard deviation. Two baselines, fitted on the model's
own training data and scored on the same split as the model, make that visible:

- ``constant``: the training-mean displacement (what a network that learned only its output bias predicts);
- ``linear``: a least-squares fit, ``d = w . x + b``, on the model's inputs over the whole window (the
  window's R and P, normalized as the model sees them); Table 1 judges its R-only models against the line on R
  and P too (:func:`smasense.nets.table1.add_baselines`).

A model is a *failed fit* unless its RMSE is at most ``(1 - min_improvement)`` times the better of the two
baselines on the judged split (``baselines`` in ``conf/pipeline.yaml``): out of distribution the constant can
beat the linear fit, and a model must beat both.

The model's side of a verdict is measured on the saved weights, not read from a card
(:mod:`smasense.nets.judged`). The fits work on any 2-D feature matrix (:meth:`LinearBaseline.fit`), so other
stages (the closed loop's inverse models, :mod:`smasense.control.inverse_scores`) score their models the same
way; :func:`window_baselines` and :func:`score` do it for :class:`~smasense.features.dataset.WindowDataset` splits.

>>> fitted = window_baselines(train_ds)                      # {"constant": ..., "linear": ...}
>>> score(fitted, {"val": val_ds, "test": test_ds})           # {"constant": {"val": mm, ...}, "linear": ...}
>>> verdict(model_rmse_mm=0.02, baseline_rmse_mm={"constant": 0.5, "linear": 0.1}, min_improvement=0.2)
"""

from __future__ import annotations

import logging
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from smasense.errors import SmasenseError

log = logging.getLogger(__name__)
BASELINES = ("constant", "linear")
# baselines some stages add beside those two (Table 1: an R-only model's line on R alone, nets/table1.py)
EXTRA_BASELINE_LABELS = {"linear_own_inputs": "the line on its own inputs"}
CHUNK_WINDOWS = 65_536  # windows gathered at a time: one copy of the data in memory, not ten


class FailedFitError(SmasenseError):
    """A model the pipeline exports or uses downstream does not clearly beat its linear baseline."""


@dataclass(frozen=True)
class ConstantBaseline:
    """Predicts the training-mean target everywhere."""

    value: float

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray) -> "ConstantBaseline":
        return cls(float(np.mean(np.asarray(y, dtype=np.float64))))

    def predict(self, x: np.ndarray) -> np.ndarray:
        return np.full(len(x), self.value)


@dataclass(frozen=True)
class LinearBaseline:
    """``y = x @ coef + intercept``, fitted by ordinary least squares."""

    coef: tuple[float, ...]
    intercept: float

    @classmethod
    def fit(cls, x: np.ndarray, y: np.ndarray) -> "LinearBaseline":
        return cls.fit_chunks([(np.asarray(x), np.asarray(y))])

    @classmethod
    def fit_chunks(cls, chunks) -> "LinearBaseline":
        """Least squares over row chunks ``(x, y)`` via the normal equations (x centred on the first chunk's
        mean, so the squared sums stay well conditioned), never holding all rows at once."""
        gram = rhs = shift = None
        n = 0
        for x, y in chunks:
            x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
            if shift is None:
                shift = x.mean(axis=0)
                gram = np.zeros((x.shape[1] + 1,) * 2)
                rhs = np.zeros(x.shape[1] + 1)
            a = np.hstack([x - shift, np.ones((len(x), 1))])
            gram += a.T @ a
            rhs += a.T @ np.asarray(y, dtype=np.float64)
            n += len(x)
        if n < 2:
            raise SmasenseError(f"linear baseline: needs at least 2 training rows, got {n}")
        beta = np.linalg.lstsq(gram, rhs, rcond=None)[0]  # lstsq: a constant input column stays harmless
        coef = beta[:-1]
        return cls(tuple(float(c) for c in coef), float(beta[-1] - shift @ coef))

    def predict(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
        return x @ np.asarray(self.coef) + self.intercept


def _window_chunks(ds) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """``(flattened windows, targets)`` of a WindowDataset, a chunk at a time."""
    ends = ds.ends.numpy()
    features, target = ds.features.numpy(), ds.target.numpy()
    for start in range(0, len(ends), CHUNK_WINDOWS):
        e = ends[start:start + CHUNK_WINDOWS]
        yield features[e[:, None] - ds.spec.offsets[None, :]].reshape(len(e), -1), target[e]


def window_baselines(train_ds) -> dict[str, ConstantBaseline | LinearBaseline]:
    """Both baselines fitted on a training WindowDataset (inputs as the model sees them)."""
    target = ds_targets(train_ds)
    return {"constant": ConstantBaseline.fit(target, target),
            "linear": LinearBaseline.fit_chunks(_window_chunks(train_ds))}


def ds_targets(ds) -> np.ndarray:
    return ds.target.numpy()[ds.ends.numpy()]


def rmse_on(baseline, ds) -> float:
    """RMSE [mm] of one fitted baseline on a WindowDataset."""
    sq, n = 0.0, 0
    for x, y in _window_chunks(ds):
        sq += float(np.sum((baseline.predict(x) - y.astype(np.float64)) ** 2))
        n += len(y)
    return float(np.sqrt(sq / n))


def score(fitted: Mapping, splits: Mapping) -> dict[str, dict[str, float]]:
    """``{baseline: {split: RMSE [mm]}}`` of fitted baselines on named WindowDataset splits."""
    return {name: {split: rmse_on(b, ds) for split, ds in splits.items()} for name, b in fitted.items()}


def verdict(model_rmse_mm: float, baseline_rmse_mm: Mapping[str, float], min_improvement: float) -> dict:
    """Whether a model clearly beats its baselines on one split.

    ``passed`` holds when the model's RMSE is at most ``(1 - min_improvement)`` times the better baseline's.
    ``vs_linear`` and ``vs_constant`` are the ratios model / baseline (< 1: the model is better).
    """
    if not 0.0 <= min_improvement < 1.0:
        raise SmasenseError(f"baselines.min_improvement must be in [0, 1), got {min_improvement}")
    linear = float(baseline_rmse_mm["linear"])
    best = min(float(v) for v in baseline_rmse_mm.values())
    ratio = float(model_rmse_mm) / linear if linear > 0 else float("inf")
    return {"passed": bool(model_rmse_mm <= (1.0 - min_improvement) * best), "vs_linear": ratio,
            "vs_constant": float(model_rmse_mm) / float(baseline_rmse_mm["constant"])
            if baseline_rmse_mm["constant"] > 0 else float("inf"),
            "min_improvement": float(min_improvement)}


def failed_fit_message(what: str, model_rmse_mm: float, baseline_rmse_mm: Mapping[str, float],
                       min_improvement: float, split: str) -> str:
    others = "".join(f", {EXTRA_BASELINE_LABELS.get(name, name)} {float(v):.4f} mm"
                     for name, v in baseline_rmse_mm.items() if name not in BASELINES)
    return (f"{what}: {split} RMSE {model_rmse_mm:.4f} mm does not beat its baselines by {100 * min_improvement:g} % "
            f"(linear least squares {baseline_rmse_mm['linear']:.4f} mm, training-mean constant "
            f"{baseline_rmse_mm['constant']:.4f} mm{others}): a failed fit")


def warn_mark(passed: bool) -> str:
    """What a Markdown table prints beside a model's verdict."""
    return "yes" if passed else "**FAILED FIT**"


JUDGE_SPLITS = ("val", "test")  # held-out splits: a verdict on the training split cannot see a failed fit


def judge_split(b) -> str:
    """``baselines.judge_split``, checked before any work."""
    split = str(b.judge_split)
    if split not in JUDGE_SPLITS:
        raise SmasenseError(f"baselines.judge_split must be one of {', '.join(JUDGE_SPLITS)}, got {split!r}")
    return split
