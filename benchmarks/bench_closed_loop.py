"""Closed-loop speed: a 60 s scenario with the self-sensing C model in the loop, on one core: the compiled
loop (the default path for PI + feedforward) against the plain Python runner (ratio), and laser feedback.
Target (issue: closedloop): at least 200x real time with self-sensing in the loop.

    python benchmarks/bench_closed_loop.py        # needs models/exports/type1/nn10 (the export stage)
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from smasense.config import compose_config
from smasense.control.controllers import PIFeedforward, fit_cubic_feedforward
from smasense.control.runner import run_closed_loop
from smasense.export.c_build import HostModel, compile_shared
from smasense.rig.excitation import multisine_with_holds
from smasense.rig.model import SimulatedRig
from smasense.rig.params import rig_from_config, wire_from_config
from smasense.rig.simulate import RunSpec, run_card


def main() -> None:
    cfg = compose_config("closedloop")
    rig, wire = rig_from_config(cfg.rig), wire_from_config(cfg.wires.type1)
    card = run_card(wire, rig, RunSpec("type1", "test", 1.0), {"_target_": "x"}, 0)
    table = pq.read_table("data/processed/type1/train.parquet", columns=["i_mA", "d_mm"])
    ff = fit_cubic_feedforward(table.column("i_mA").to_numpy(), table.column("d_mm").to_numpy())
    target = multisine_with_holds(60, 1000, np.random.default_rng(0), low=0.5, high=2.5)
    with tempfile.TemporaryDirectory() as tmp:
        host = HostModel(compile_shared(Path("models/exports/type1/nn10/c/sma_nn10.c"), Path(tmp) / "m.so"),
                         "sma_nn10", 10, 2)
        def run(fb, compiled, tgt=target):
            t0 = time.perf_counter()
            run_closed_loop(SimulatedRig(wire, rig, seed=1), PIFeedforward(27, 108, 10.8, ff, 0, 90, 1e-3), tgt, fb,
                            estimator=host, card=card, warmup_s=2.0, compiled=compiled)
            return (2.0 + len(tgt) / 1000) / (time.perf_counter() - t0)

        run("self_sensing", True, target[:1000])  # JIT warm-up of the compiled loop
        rates = {(fb, c): run(fb, c) for fb in ("self_sensing", "laser") for c in (True, False)}
    print("62 s of closed loop (2 s warm-up + 60 s scenario), PI + feedforward, one core:")
    for fb in ("self_sensing", "laser"):
        fast, slow = rates[(fb, True)], rates[(fb, False)]
        print(f"{fb:12s} feedback: compiled {fast:6.1f}x real time, Python runner {slow:5.1f}x, ratio {fast / slow:.1f}")
    print("target: >= 200x real time with self-sensing in the loop")


if __name__ == "__main__":
    main()
