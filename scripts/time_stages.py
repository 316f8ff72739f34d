"""Run a DVC command (default: ``make run``) and print how long each pipeline stage took.

    python scripts/time_stages.py                  # make run: venv (if needed) + dvc repro, timed per stage
    python scripts/time_stages.py -- dvc exp run -S profile=smoke

The command's output is passed through; a stage's time runs from DVC's "Running stage 'x'" line to the next
stage's line (or the end), so it includes the stage's start-up. The table goes to stdout at the end, and to
``--json`` if given.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from pathlib import Path

STAGE_LINE = re.compile(r"Running stage '([\w-]+)'")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the timings here")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the command (after --); default: make run")
    args = parser.parse_args()
    command = [c for c in args.command if c != "--"] or ["make", "run"]
    started = time.perf_counter()
    marks: list[tuple[str, float]] = [("(before the first stage: set-up)", 0.0)]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
    assert proc.stdout is not None
    for line in proc.stdout:
        sys.stdout.write(line)
        match = STAGE_LINE.search(line)
        if match:
            marks.append((match.group(1), time.perf_counter() - started))
    rc = proc.wait()
    total = time.perf_counter() - started
    rows = [(name, (marks[k + 1][1] if k + 1 < len(marks) else total) - at) for k, (name, at) in enumerate(marks)]
    print(f"\n{'stage':<34} {'s':>8} {'min':>6}")
    for name, seconds in rows:
        print(f"{name:<34} {seconds:8.1f} {seconds / 60:6.1f}")
    print(f"{'total (' + ' '.join(command) + ')':<34} {total:8.1f} {total / 60:6.1f}   exit status {rc}")
    if args.json:
        args.json.write_text(json.dumps({"command": command, "exit_status": rc, "total_s": total,
                                         "stages_s": dict(rows)}, indent=2))
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
