"""map_jobs' per-job wrapper: one intra-op thread per job, torch loaded only where a job uses it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest


def test_a_job_without_torch_does_not_load_it_and_gets_one_thread_if_it_does():
    # in a fresh interpreter (a new worker's state): no torch import for a job that never uses it (about 2 s a
    # worker), and OMP_NUM_THREADS=1 for torch to read if the job imports it later
    code = textwrap.dedent("""
        import os, sys
        from smasense.util.parallel import _single_threaded
        _single_threaded(len, ((),))
        assert "torch" not in sys.modules, "torch loaded for a job that does not use it"
        assert os.environ.get("OMP_NUM_THREADS") == "1", os.environ.get("OMP_NUM_THREADS")
    """)
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr[-2000:]


@pytest.mark.parametrize("n_jobs", [0, -1])
def test_n_jobs_below_one_is_a_config_error_naming_the_value(n_jobs):
    from smasense.errors import ConfigError
    from smasense.util.parallel import map_jobs

    with pytest.raises(ConfigError, match=f"n_jobs must be >= 1 .*got {n_jobs}"):
        map_jobs(abs, [(1,), (2,)], n_jobs)
