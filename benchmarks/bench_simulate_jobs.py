"""The simulate stage with its runs one after another (simulate.n_jobs=1) and side by side (n_jobs=2), one run.

    python benchmarks/bench_simulate_jobs.py                       # profile full: 14 wires x 3 splits (~1 min each)
    python benchmarks/bench_simulate_jobs.py --profile smoke       # seconds

Prints the stage's wall and CPU time (this process and its workers) for each setting side by side, and checks
that both wrote byte-identical raw logs and figures (each run has its own seeded streams). The JIT cache is
warmed first so neither setting pays the compilation. On a machine whose cores are shared the wall time counts
the other processes' load: compare the two lines of one run, and note the load average printed with them.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import resource
import tempfile
import time
from pathlib import Path

from joblib.externals.loky import get_reusable_executor

from smasense.config import compose_config
from smasense.paths import reference_dir
from smasense.rig.simulate import run_stage


def cpu_s() -> float:
    """CPU seconds of this process and of its finished children (the pool's workers)."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def simulate(root: Path, profile: str, n_jobs: int) -> tuple[float, float]:
    cfg = compose_config("simulate", [f"profile={profile}", f"paths.root={root}", f"paths.reference={reference_dir()}",
                                      "tracking.enabled=false", f"simulate.n_jobs={n_jobs}"])
    t0, c0 = time.perf_counter(), cpu_s()
    run_stage(cfg)
    wall = time.perf_counter() - t0
    if n_jobs > 1:
        get_reusable_executor().shutdown(wait=True)  # the pool's workers ended: their CPU time is counted
    return wall, cpu_s() - c0


def same_files(a: Path, b: Path) -> bool:
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file() and p.name != "simulate.json")
    return bool(files) and all(filecmp.cmp(a / f, b / f, shallow=False) for f in files)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--profile", default="full")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        simulate(tmp / "warmup", "smoke", 1)  # numba's cache, for both settings alike
        rows = {n: simulate(tmp / f"n_jobs_{n}", args.profile, n) for n in (1, 2)}
        identical = same_files(tmp / "n_jobs_1", tmp / "n_jobs_2")
    load = os.getloadavg()[0]
    print(f"simulate stage, profile {args.profile}, {os.cpu_count()} cores, load average {load:.1f}")
    for n, (wall, cpu) in rows.items():
        print(f"  simulate.n_jobs={n}: {wall:7.1f} s wall, {cpu:7.1f} s CPU (this process and its workers)")
    print(f"  ratio n_jobs=1 / n_jobs=2 wall: {rows[1][0] / rows[2][0]:.2f}")
    print(f"  raw logs and figures byte-identical: {identical}")


if __name__ == "__main__":
    main()
