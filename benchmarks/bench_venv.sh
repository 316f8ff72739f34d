#!/usr/bin/env bash
# The set-up `make venv` does, with and without pip's byte-compilation, side by side (alternated, twice each):
# seconds to install, then seconds of the first import of the pipeline's heavy packages (where --no-compile
# pays its compilation). Run from the repository root: bash benchmarks/bench_venv.sh [rounds]
set -u
ROOT=$(pwd); WORK=$(mktemp -d); trap 'rm -rf "$WORK"' EXIT
cp -r "$ROOT/pyproject.toml" "$ROOT/README.md" "$ROOT/src" "$WORK/"
cd "$WORK"
for round in $(seq "${1:-2}"); do
  for mode in compile no-compile; do
    rm -rf v && python3 -m venv v && v/bin/python -m pip install --quiet --upgrade pip >/dev/null 2>&1
    flag=$([ "$mode" = no-compile ] && echo --no-compile || true)
    s=$(date +%s.%N); v/bin/python -m pip install --quiet $flag -e '.[dev]' >/dev/null 2>&1; m=$(date +%s.%N)
    v/bin/python -c "import torch, mlflow, dvc.api, hydra, onnxruntime, optuna, pandas, pyarrow, numba, lightning"
    e=$(date +%s.%N)
    python3 -c "s,m,e=$s,$m,$e; print(f'round $round {\"$mode\":>10}: install {m-s:6.1f} s, first import {e-m:5.1f} s, total {e-s:6.1f} s')"
  done
done
