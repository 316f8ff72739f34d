"""Hydra's basic sweeper, composing only the first job of each batch before launching it (conf/train.yaml).

Why: ``BasicSweeper`` composes every job's config in the main process before it launches any, to fail early;
the launcher's workers then compose each one again. This project's config takes about 0.6 s of CPU to compose
(the 12 jobs of the sweep: 6.8 s), all of it before the first job starts, with both cores idle. Composing the
first job still stops a sweep whose shared overrides or config are wrong before any work; a job's own bad choice
(``model=nn99``) stops the sweep when that job composes its config, its first step, with the same Hydra error.
"""

from __future__ import annotations

from typing import Sequence

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper


class FirstJobCheckedSweeper(BasicSweeper):
    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        super().validate_batch_is_legal(batch[:1])
