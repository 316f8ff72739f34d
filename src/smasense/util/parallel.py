"""Independent jobs on the machine's cores: one process per job, one thread per process.

The pipeline's small jobs (a controller's Optuna study, a batch of closed-loop runs) are single-threaded Python
loops; running them in ``n_jobs`` processes is what uses the cores. A worker keeps to one thread so ``n_jobs``
workers on ``n_jobs`` cores do not oversubscribe them (torch would otherwise start one thread per core in each).
"""

from __future__ import annotations

import os
import sys
from typing import Any, Callable, Iterable


def _single_threaded(fn: Callable, args: tuple) -> Any:
    """``fn(*args)`` with one intra-op thread. torch is not imported for a job that does not use it (a worker's
    first ``import torch`` costs about 2 s: the simulate stage's jobs never need it); one the job imports
    itself starts with one thread (``OMP_NUM_THREADS``, which torch reads when it loads)."""
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)
    else:
        os.environ["OMP_NUM_THREADS"] = "1"
    return fn(*args)


def map_jobs(fn: Callable, jobs: Iterable[tuple], n_jobs: int, progress: str | None = None) -> list:
    """``[fn(*args) for args in jobs]`` in ``n_jobs`` processes (joblib), in the order of ``jobs``; ``n_jobs`` 1
    runs them here, in this process, one after another (the same results: every job is deterministic).
    ``progress``: a progress bar with this label, advanced as jobs finish."""
    from tqdm.auto import tqdm

    if int(n_jobs) < 1:  # joblib would say so with a traceback (its -1 and below, all cores, are not ours)
        from smasense.errors import ConfigError

        raise ConfigError(f"n_jobs must be >= 1 (processes, one core each), got {n_jobs}")
    jobs = list(jobs)
    bar = tqdm(total=len(jobs), desc=progress, unit="job", disable=progress is None)
    if int(n_jobs) == 1 or len(jobs) <= 1:
        results = []
        for args in jobs:
            results.append(fn(*args))
            bar.update()
        bar.close()
        return results
    from joblib import Parallel, delayed

    results = []
    for result in Parallel(n_jobs=int(n_jobs), return_as="generator")(delayed(_single_threaded)(fn, args)
                                                                       for args in jobs):
        results.append(result)  # in the order of jobs
        bar.update()
    bar.close()
    return results
