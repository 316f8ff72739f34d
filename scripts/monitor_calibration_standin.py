# Usage (repository root, PYTHONPATH=src): python scripts/monitor_calibration_standin.py; then the closed loop with
# closedloop.estimator_source=aggregate calibrates its monitor on these data (docs/measurements/tune_objective_reduced/monitor_*).
# It OVERWRITES models/aggregate (the aggregate stage's DVC output): run it in a scratch checkout only.
# A stand-in for the aggregate stage's training data (its run is not available here): the characterization train
# split plus laser closed-loop runs of every controller (seed gains) on the tuning scenario, a training-only
# target; val: the characterization val split. The estimator: the sweep's export.
import shutil, numpy as np, pyarrow as pa, pyarrow.parquet as pq
from pathlib import Path
from smasense.config import compose_config
from smasense.control.stage import load_wire, Job, simulate_job, split_signals
from smasense.rig.params import rig_from_config
cfg = compose_config("closedloop", ["closedloop.estimator_source=sweep", "closedloop.wires=[type1]"])
rig0 = rig_from_config(cfg.rig)
ctx = load_wire(cfg, "type1", rig0, None)
d = Path("data/processed/type1"); tr = split_signals(d, "train")
parts = [tr]
for k, c in enumerate(("pi_feedforward", "sliding_mode_nn", "nn_direct_online", "preisach_mrac")):
    out, setting = simulate_job(cfg, ctx, rig0, Job("type1", "tune_multisine", c, "laser", "seed"), None, compiled=False, record_adc=True)
    card = setting["card"]; cal, adc = card["calibration"], card["adc"]
    vpc = adc["reference_V"] / ((1 << int(adc["bits"])) - 1)
    nw = len(out["v_adc"]) - len(out["true_mm"])
    v = (cal["v"]["gain_per_V"] * vpc * out["v_adc"] + cal["v"]["offset"])[nw:]
    i = (cal["i"]["gain_per_V"] * vpc * out["i_adc"] + cal["i"]["offset"])[nw:]
    parts.append({"segment": np.full(len(v), int(tr["segment"].max()) + 1 + k), "v_V": v, "i_mA": i, "d_mm": out["true_mm"]})
dst = Path("models/aggregate/processed/type1"); dst.mkdir(parents=True, exist_ok=True)
pq.write_table(pa.table({c: np.concatenate([p[c] for p in parts]) for c in ("segment", "v_V", "i_mA", "d_mm")}), dst / "train.parquet")
shutil.copy(d / "val.parquet", dst / "val.parquet"); shutil.copy(d / "spec.json", dst / "spec.json")
e = Path("models/aggregate/exports/type1/nn10/c"); e.mkdir(parents=True, exist_ok=True)
for f in Path("models/exports/type1/nn10/c").iterdir(): shutil.copy(f, e / f.name)
print("ok", sum(len(p["v_V"]) for p in parts))
