"""Ingest, preprocessing and training-batch throughput on one core, each beside its plain baseline.

    python benchmarks/bench_ingest_preprocess.py [--minutes 30]

1. ingest (read + validate + convert one raw CSV) rows/s, against plain ``pandas.read_csv(path)`` with
   default options on the same file (ratio; target: >= 1 million rows/s);
2. preprocessing (R, P, filter, windows of one run) samples/s;
3. training batches/s of ``window_loader`` against a naive per-sample ``Dataset.__getitem__`` with the
   default DataLoader collation (ratio).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core, whatever the libraries do
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import torch  # noqa: E402

torch.set_num_threads(1)

from smasense.config import compose_config  # noqa: E402
from smasense.features.dataset import WindowDataset, window_loader  # noqa: E402
from smasense.features.preprocess import FeatureSettings, process_run  # noqa: E402
from smasense.logs.ingest import IngestSettings, ingest_file, interim_table  # noqa: E402
from smasense.logs.writer import write_run  # noqa: E402
from smasense.rig.params import rig_from_config, wire_from_config  # noqa: E402
from smasense.rig.simulate import RunSpec, run_card, simulate_run  # noqa: E402
from smasense.rig.excitation import random_amplitude_frequency  # noqa: E402


def best_of(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


class NaiveWindows(torch.utils.data.Dataset):
    """The obvious baseline: one window per __getitem__, collated by the default DataLoader."""

    def __init__(self, ds: WindowDataset):
        self.x, self.y, self.ends, self.offsets = ds.features.numpy(), ds.target.numpy(), ds.ends.numpy(), ds.spec.offsets

    def __len__(self):
        return len(self.ends)

    def __getitem__(self, k):
        t = self.ends[k]
        return torch.from_numpy(self.x[t - self.offsets]), torch.tensor(self.y[t])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=30.0, help="length of the benchmark log (1 kHz)")
    ap.add_argument("--batches", type=int, default=200, help="training batches to time (batch size 512)")
    args = ap.parse_args()
    cfg = compose_config("simulate")
    rig, wire = rig_from_config(cfg.rig), wire_from_config(cfg.wires.type1)
    spec = RunSpec("type1", "train", args.minutes * 60)
    trace, _ = simulate_run(wire, rig, random_amplitude_frequency, spec, 0)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "type1"
        csv, _ = write_run(folder, "type1_train", trace.v_adc, trace.i_adc, trace.laser_adc,
                           run_card(wire, rig, spec, cfg.excitation, 0))
        n = len(trace)
        mb = csv.stat().st_size / 1e6
        settings = IngestSettings(1000.0, {"v_V": (-1, 30), "i_mA": (-1, 300), "laser_mm": (-1, 11)}, "fail", {"type1"})
        t_ingest, (validated, _, _) = best_of(lambda: ingest_file(csv, "type1", settings))
        t_pandas, _ = best_of(lambda: pd.read_csv(csv))
        print(f"log: {n:,} rows, {mb:.1f} MB CSV, one core")
        print(f"ingest (read+validate+convert): {n / t_ingest:12,.0f} rows/s ({t_ingest:.2f} s)")
        print(f"pandas.read_csv (defaults)    : {n / t_pandas:12,.0f} rows/s ({t_pandas:.2f} s)")
        print(f"  ratio ingest / pandas.read_csv: {t_pandas / t_ingest:.2f}")

        fs = FeatureSettings.from_config(compose_config("preprocess").features)
        table = interim_table(validated, 1000.0)
        t_pre, cols = best_of(lambda: process_run(table, fs))
        print(f"preprocess (R, P, filter, windows): {n / t_pre:12,.0f} samples/s ({t_pre:.2f} s)")

    ends = np.flatnonzero(cols["window_end"])
    x = np.stack([cols["R_ohm"], cols["P_W"]], axis=1)
    ds = WindowDataset((x - x.mean(0)) / x.std(0), cols["d_mm"], ends, fs.window)

    def time_loader(loader):
        it = iter(loader)
        next(it)
        t0 = time.perf_counter()
        for _ in range(args.batches):
            next(it)
        return args.batches / (time.perf_counter() - t0)

    fast = time_loader(window_loader(ds, 512, shuffle=True, seed=0))
    naive = time_loader(torch.utils.data.DataLoader(NaiveWindows(ds), batch_size=512, shuffle=True))
    print(f"batches of 512 windows: window_loader {fast:9,.0f} batches/s, naive per-sample Dataset {naive:7,.1f} "
          f"batches/s, ratio {fast / naive:.0f}")


if __name__ == "__main__":
    main()
