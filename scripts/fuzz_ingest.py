"""A longer fuzz run of ingest: the properties of tests/logs/test_fuzz_ingest.py with many more examples.

    python scripts/fuzz_ingest.py [--examples 5000] [--long-examples 100] [--seed 0]

Besides the short logs (1-60 rows), ``--long-examples`` damaged physical-unit logs of 2001-4000 rows from DAQ
clocks up to 1500 ppm off, so that the clock's rate fit, its refits and the 1000 ppm limit run.

Prints, per property, the number of examples run, how they ended (rows or a clear rejection) and the
result; exits 1 with the falsifying example on the first broken promise.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "logs"))

from hypothesis import HealthCheck, given, seed, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from damage import check_damaged_log, damaged_logs  # noqa: E402


def run(name: str, local_only: bool, examples: int, seed_value: int, root: Path, long_physical: bool = False) -> bool:
    outcomes: Counter = Counter()

    @seed(seed_value)
    @settings(max_examples=examples, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(case=damaged_logs(local_only=local_only, long_physical=long_physical),
           block_bytes=st.integers(5, 300) if not long_physical else st.integers(200, 5000))
    def prop(case, block_bytes):
        data, valid, local = case
        folder = Path(tempfile.mkdtemp(dir=root))
        outcomes[check_damaged_log(folder, data, valid, local, block_bytes)] += 1

    t0 = time.perf_counter()
    try:
        prop()
        ok = True
    except Exception as exc:  # a falsified property: the example is in the exception's notes
        print(f"{name}: FAILED after {sum(outcomes.values())} examples: {type(exc).__name__}: {exc}")
        traceback.print_exception(exc, limit=-3, file=sys.stdout)
        ok = False
    n = sum(outcomes.values())
    if ok:
        print(f"{name}: {n} examples, {outcomes['rows']} ingested with rows, {outcomes['rejected']} rejected "
              f"with an IngestError, 0 broken promises ({time.perf_counter() - t0:.0f} s): PASSED")
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--examples", type=int, default=5000, help="examples per property")
    ap.add_argument("--long-examples", type=int, default=100, help="examples per property, long physical logs")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ok = run("any damage", False, args.examples, args.seed, Path(tmp))
        ok &= run("one local damage", True, args.examples, args.seed, Path(tmp))
        ok &= run("any damage, long physical", False, args.long_examples, args.seed, Path(tmp), True)
        ok &= run("one local damage, long physical", True, args.long_examples, args.seed, Path(tmp), True)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
