"""Train one model with overrides; save predictions (all splits) + history. usage: exp.py TAG model key=val ..."""
import json, sys, tempfile, time
from pathlib import Path
import numpy as np, torch
from omegaconf import OmegaConf
from smasense.config import compose_config
from smasense.nets.module import SelfSensingModule
from smasense.nets.train import fit, load_training_data, score_splits

tag, model, *ov = sys.argv[1:]
torch.set_num_threads(1); torch.use_deterministic_algorithms(True)
cfg = compose_config("train", [f"model={model}", "wire=type1", "tracking.enabled=false", *ov])
t = cfg.train
torch.manual_seed(int(t.seed))
spec, arch, norm, data = load_training_data(cfg)
import os
from smasense.features.dataset import WindowDataset
from smasense.features.windows import WindowSpec
if os.environ.get("LAG"):
    lag = int(os.environ["LAG"]); w = WindowSpec(10, lag)
    for k, ds in list(data.items()):
        ends = ds.ends.numpy(); ends = ends[ends >= 64 + w.span_samples]
        data[k] = WindowDataset(ds.features.numpy(), ds.target.numpy(), ends, w)
if os.environ.get("MINEND"):  # common scoring set for comparisons with LAG runs
    mn = int(os.environ["MINEND"])
    for k, ds in list(data.items()):
        ends = ds.ends.numpy(); data[k] = WindowDataset(ds.features.numpy(), ds.target.numpy(), ends[ends >= mn], ds.spec)
module = SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas), output_bias_mm=float(data["train"].target.mean()))
with tempfile.TemporaryDirectory() as tmp:
    r = fit(module, data["train"], data["val"], t, Path(tmp))
m, preds = score_splits(module.net.eval(), data, float(spec["target_max_mm"]), 8192)
out = {"tag": tag, "model": model, "ov": ov, "epochs": r.epochs, "best": r.best_epoch, "stop": r.stopped_by,
       "wall": r.seconds, "cpu": r.cpu_seconds, "optimizer": r.optimizer, **{k: v for k, v in m.items() if "rmse" in k}}
print(json.dumps(out), flush=True)
with open("/tmp/nn10x/results.jsonl", "a") as f: f.write(json.dumps(out) + "\n")
np.savez_compressed(f"/tmp/nn10x/{tag}.npz", **{f"{s}_{k}": v for s, (e, tr, p) in preds.items() for k, v in (("ends", e), ("true", tr), ("pred", p))},
                    hist=np.array([[h["train_loss"], h["val_loss"], h["lr"]] for h in r.history]))
