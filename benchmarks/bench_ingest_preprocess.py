"""Ingest, preprocessing and training-batch throughput on one core, each beside its plain baseline.

    python benchmarks/bench_ingest_preprocess.py [--minutes 30] [--big-GB 2] [--repeat 9] [--names-line-KB 1024]

(without ``nice``, on a machine as quiet as it gets: the ratios are of timings alternated in one run)

1. ingest rows/s against plain ``pandas.read_csv(path)`` on the same file, in memory, timed alternately,
   median of ``--repeat`` each (ratio pandas time / ingest time; target >= 1.0). Like with like: both read
   the whole file from the page cache into numeric arrays in memory. pandas: default options (C parser,
   type inference; no check of any kind). ingest (``ingest_file``): the run card read and checked, every
   line split and parsed (numbers exactly as Python's ``float``), every row-level check (missing, non-numeric,
   non-integer, ranges, saturation), the tick order judged (jumps, order, duplicates, gaps into segments),
   ADC counts converted to V, mA, mm, every rejected row recorded with its line and reason;
   ... for the log as written (LF), with CRLF line ends, in physical units, and in physical units as
   pandas' ``to_csv`` writes float64 (17 significant digits), side by side;
1a. the same two with their output written as the stage writes it: ingest streamed to its interim Parquet
   (zstd) and quarantine CSV (``ingest_to_files``), pandas ``read_csv`` then ``to_parquet`` (zstd);
1b. bounded memory: a ``--big-GB`` ADC log (generated in a temporary folder, deleted after) ingested the
   way the stage does it (streamed to its interim Parquet), in a child process: its peak RSS beside the
   child's RSS after imports, and the rows/s;
1c. damage: a line holding the header repeated to ``--names-line-KB`` (a header is looked for behind a row cut
   off at each column name: the work must grow with the line, not its square), seconds of the ingest;
2. preprocessing (R, P, filter, windows of one run) samples/s;
3. training batches/s of ``window_loader`` against a naive per-sample ``Dataset.__getitem__`` with the
   default DataLoader collation (ratio).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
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
from smasense.logs.ingest import IngestSettings, ingest_file, ingest_to_files, interim_table  # noqa: E402
from smasense.logs.writer import write_run  # noqa: E402
from smasense.rig.params import rig_from_config, wire_from_config  # noqa: E402
from smasense.rig.simulate import RunSpec, run_card, simulate_run  # noqa: E402
from smasense.rig.excitation import random_amplitude_frequency  # noqa: E402


def alternate_median_of(fns, repeat, faults=None):
    """Median wall and CPU time of each function, run alternately (the CPU is shared: both see the same load;
    the process's CPU time is the less disturbed by other processes on a crowded machine). ``faults``, a list,
    receives the median minor page faults of each: both share one allocator, whose state decides whether
    their buffers come back warm from the heap or fresh, faulted in page by page."""
    wall, cpu, flt = [[] for _ in fns], [[] for _ in fns], [[] for _ in fns]
    for _ in range(repeat):
        for k, fn in enumerate(fns):
            f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
            flt[k].append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
    if faults is not None:
        faults.extend(int(np.median(f)) for f in flt)
    return [float(np.median(t)) for t in wall], [float(np.median(t)) for t in cpu]


_BIG_CHILD = """
import sys, time
from pathlib import Path
from smasense.logs.ingest import IngestSettings, ingest_to_files

def status_MB(key):
    return [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith(key)][0] / 1024

settings = IngestSettings(1000.0, {"v_V": (-1, 30), "i_mA": (-1, 300), "laser_mm": (-1, 11)}, "fail", {"type1"})
ingest_to_files(Path(sys.argv[3]), "type1", settings, Path(sys.argv[2]))  # compiles (or loads) the kernels
base_MB = status_MB("VmRSS")
open("/proc/self/clear_refs", "w").write("5")  # peak RSS from here on: the ingest's, not the compiler's
t0 = time.perf_counter()
entry = ingest_to_files(Path(sys.argv[1]), "type1", settings, Path(sys.argv[2]))
dt = time.perf_counter() - t0
print(base_MB, status_MB("VmHWM"), entry["rows_in"], entry["rows_kept"], entry["rows_quarantined"], dt)
"""


def write_big_log(folder: Path, card_from: Path, target_bytes: float, name: str = "big") -> Path:
    """An ADC log of about ``target_bytes`` (ticks 0.., counts from a fixed-seed generator) beside a run card."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(0)
    path = folder / f"{name}.csv"
    (folder / f"{name}.run.yaml").write_text(card_from.read_text().replace("run_id: type1_train", f"run_id: {name}"))
    rows_per_batch, start = min(2_000_000, int(target_bytes / 20) + 1), 0
    with open(path, "wb") as f:
        f.write(b"sample,v_adc,i_adc,laser_adc\n")
        while f.tell() < target_bytes:
            table = pa.table({"sample": np.arange(start, start + rows_per_batch),
                              **{c: rng.integers(100, 60000, rows_per_batch) for c in ("v_adc", "i_adc", "laser_adc")}})
            pacsv.write_csv(table, f, write_options=pacsv.WriteOptions(include_header=False, quoting_style="none"))
            start += rows_per_batch
    return path


def big_log_rss(folder: Path, card_from: Path, gigabytes: float) -> None:
    small = write_big_log(folder, card_from, 1e6, name="small")
    path = write_big_log(folder, card_from, gigabytes * 1e9)
    size_GB = path.stat().st_size / 1e9
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", _BIG_CHILD, str(path), str(folder / "interim"), str(small)], env=env,
                         capture_output=True, text=True, check=True).stdout.split()
    base_MB, peak_MB, rows_in, kept, quarantined, dt = (float(x) for x in out)
    path.unlink()
    print(f"big log: {size_GB:.2f} GB CSV, {rows_in:,.0f} rows in, {kept:,.0f} kept, {quarantined:,.0f} quarantined; "
          f"streamed ingest {rows_in / dt:,.0f} rows/s ({dt:.0f} s)")
    print(f"  peak RSS during the ingest {peak_MB:,.0f} MB (RSS before it, kernels compiled: {base_MB:,.0f} MB; "
          f"the file is {size_GB * 1e3:,.0f} MB)")


def variants_of(csv: Path, validated) -> dict[str, Path]:
    """The benchmark log as written, with CRLF line ends, in physical units (t_s, V, mA, mm, with the decimals
    of a DAQ export), and in physical units as pandas' ``to_csv`` writes float64 columns (the shortest text that
    reads back as the same float: up to 17 significant digits, ``0.30000000000000004``), each beside its own
    run card."""
    card = csv.with_name(csv.stem + ".run.yaml").read_text()
    crlf = csv.with_name("crlf.csv")
    crlf.write_bytes(csv.read_bytes().replace(b"\n", b"\r\n"))
    physical = csv.with_name("physical.csv")
    with open(physical, "w") as f:
        f.write("t_s,v_V,i_mA,laser_mm\n")
        for k, v, i, d in zip(validated.sample.tolist(), validated.v_V.tolist(), validated.i_mA.tolist(),
                              validated.d_mm.tolist()):
            f.write(f"{k / 1000:.3f},{v:.5f},{i:.4f},{d:.5f}\n")
    pandas_physical = csv.with_name("pandas_physical.csv")
    pd.DataFrame({"t_s": validated.sample / 1000, "v_V": validated.v_V, "i_mA": validated.i_mA,
                  "laser_mm": validated.d_mm}).to_csv(pandas_physical, index=False)
    for path in (crlf, physical, pandas_physical):
        path.with_name(path.stem + ".run.yaml").write_text(card)
    return {"ADC counts, LF": csv, "ADC counts, CRLF": crlf, "physical units, LF": physical,
            "physical, pandas to_csv": pandas_physical}


def names_line_seconds(folder: Path, card_from: Path, kilobytes: float) -> None:
    """Ingest of a 50-row ADC log whose one line is a row cut off followed by the header repeated to ``kilobytes``
    (damage: the names many times over on one line; a header is looked for behind the cut row)."""
    header = "sample,v_adc,i_adc,laser_adc"
    names = ",".join([header] * max(1, int(kilobytes * 1024 / (len(header) + 1))))
    rows = [f"{k},{10000 + k},{20000 + k},{13000 + k}" for k in range(50)]
    rows[10] = "10,10010," + names
    path = folder / "names_line.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    path.with_name("names_line.run.yaml").write_text(card_from.read_text().replace("run_id: type1_train",
                                                                                   "run_id: names_line"))
    settings = IngestSettings(1000.0, {"v_V": (-1, 30), "i_mA": (-1, 300), "laser_mm": (-1, 11)}, "fail", {"type1"})
    t0 = time.perf_counter()
    entry = ingest_file(path, "type1", settings)[2]
    dt = time.perf_counter() - t0
    print(f"a line of repeated column names, {len(names) / 1024:,.0f} KiB: ingest {dt:.3f} s "
          f"({entry['rows_kept']} rows kept, {entry['rows_quarantined']} quarantined)")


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
    ap.add_argument("--repeat", type=int, default=9, help="timings of ingest and pandas (median, alternately)")
    ap.add_argument("--big-GB", type=float, default=2.0, help="size of the bounded-memory log (0: skip)")
    ap.add_argument("--names-line-KB", type=float, nargs="*", default=[1024.0],
                    help="lengths of a line of repeated column names (damage) to time ingest on")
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
        validated, _, entry = ingest_file(csv, "type1", settings)  # compiles the scanner (cached on disk)
        assert entry["rows_kept"] == n, entry
        print(f"log: {n:,} rows, {mb:.1f} MB CSV, one core, median of {args.repeat} each, timed alternately "
              f"(load average {os.getloadavg()[0]:.1f})")
        for name, variant in variants_of(csv, validated).items():
            assert ingest_file(variant, "type1", settings)[2]["rows_kept"] == n, name
            faults: list[int] = []
            (t_ingest, t_pandas), (c_ingest, c_pandas) = alternate_median_of(
                [lambda: ingest_file(variant, "type1", settings), lambda: pd.read_csv(variant)], args.repeat, faults)
            print(f"{name:<24} ingest {n / t_ingest:12,.0f} rows/s ({t_ingest:.3f} s; CPU {c_ingest:.3f} s), "
                  f"pandas.read_csv {n / t_pandas:12,.0f} rows/s ({t_pandas:.3f} s; CPU {c_pandas:.3f} s), "
                  f"ratio ingest / pandas {t_pandas / t_ingest:.2f} (wall), {c_pandas / c_ingest:.2f} (CPU); "
                  f"page faults per call {faults[0]:,} / {faults[1]:,}")
        out = Path(tmp) / "out"
        out.mkdir()
        (t_stage, t_pandas_pq), _ = alternate_median_of([
            lambda: ingest_to_files(csv, "type1", settings, out / "interim"),
            lambda: pd.read_csv(csv).to_parquet(out / "pandas.parquet", compression="zstd")], args.repeat)
        print(f"with the output written: ingest to interim Parquet + quarantine {n / t_stage:12,.0f} rows/s "
              f"({t_stage:.3f} s), pandas read_csv + to_parquet {n / t_pandas_pq:12,.0f} rows/s "
              f"({t_pandas_pq:.3f} s), ratio {t_pandas_pq / t_stage:.2f}")
        for kilobytes in args.names_line_KB:
            names_line_seconds(Path(tmp), csv.with_name("type1_train.run.yaml"), kilobytes)
        if args.big_GB > 0:
            big_log_rss(Path(tmp), csv.with_name("type1_train.run.yaml"), args.big_GB)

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
