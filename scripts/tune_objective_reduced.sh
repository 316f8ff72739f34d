#!/bin/bash
# The tune stage's objective, before/after at reduced size: tune (n_trials, default 20) then the closed loop
# (type 1; paper_multisine, step, staircase_load, ambient_18C, noise_x2, preload_120 at full duration), with
# the code of a source tree and the sweep's exported NN10, into OUT/{gains.yaml,reports/,tune.log,cl.log}.
#   scripts/tune_objective_reduced.sh SRC_DIR OUT [overrides...]    (SRC_DIR: a tree with src/, pipelines/, conf/;
#   e.g. `git archive 786a83e src pipelines conf | tar -x -C /tmp/before` for the laser-only objective)
#   python scripts/compare_closed_loop.py BEFORE/reports/closed_loop.json AFTER/reports/closed_loop.json
# Needs data/processed/type1 and models/exports/type1/nn10/c under the repository root (the working folder).
set -e
TREE=$(cd "$1" && pwd); OUT=$2; shift 2
export PYTHONPATH=$TREE/src MLFLOW_DISABLE_TELEMETRY=true
mkdir -p "$OUT/reports"
COMMON="tracking.enabled=false paths.reports=$OUT/reports closedloop.tuned_gains_file=$OUT/gains.yaml
        closedloop.estimator_source=sweep closedloop.wires=[type1] closedloop.plot_scenarios=[]
        closedloop.scenarios=[paper_multisine,step,staircase_load,ambient_18C,noise_x2,preload_120]"
/usr/bin/time -f "tune wall %e s" nice -n 10 python "$TREE/pipelines/tune.py" $COMMON tune.n_trials=${NTRIALS:-20} "$@" \
    > "$OUT/tune.log" 2>&1
/usr/bin/time -f "closedloop wall %e s" nice -n 10 python "$TREE/pipelines/closed_loop.py" $COMMON "$@" > "$OUT/cl.log" 2>&1
tail -1 "$OUT/tune.log"; tail -1 "$OUT/cl.log"
