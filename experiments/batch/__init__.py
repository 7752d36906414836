"""Batch experiments: a TOML grid of planning tasks, run on a local pool or a Dask cluster
into a resumable results store, then summarised (``stanceplan experiment run|report``).

>>> from experiments.batch import load_batch, run_batch, write_report
>>> summary = run_batch(load_batch("experiments/batches/planning.toml"), "results/planning")
>>> write_report("results/planning")
"""

from .config import BatchConfig, load_batch
from .errors import BatchError, StoreError
from .report import write_report
from .run import BatchInterrupted, BatchSummary, run_batch
from .store import ResultsStore
from .task import STATUSES, Task, code_version, run_task, task_key

__all__ = [
    "STATUSES",
    "BatchConfig",
    "BatchError",
    "BatchInterrupted",
    "BatchSummary",
    "ResultsStore",
    "StoreError",
    "Task",
    "code_version",
    "load_batch",
    "run_batch",
    "run_task",
    "task_key",
    "write_report",
]
