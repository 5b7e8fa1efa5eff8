"""A small executor interface for running independent simulation tasks.

``Executor.run(fn, tasks)`` yields ``(index, result)`` as tasks finish. Serial and process-pool
engines are provided; another engine (a cluster queue, threads) only needs the same method.
Results never depend on the engine: each task is a pure function of its inputs.
"""
from __future__ import annotations

import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable, Iterable, Iterator, Protocol


class Executor(Protocol):
    def run(self, fn: Callable, tasks: list) -> Iterator[tuple[int, object]]: ...


class SerialExecutor:
    """Runs the tasks one after the other in this process."""

    def run(self, fn, tasks):
        for i, task in enumerate(tasks):
            yield i, fn(task)


class ProcessExecutor:
    """Runs the tasks in a pool of worker processes (one per core by default)."""

    def __init__(self, jobs: int | None = None):
        self.jobs = max(1, jobs or os.cpu_count() or 1)

    def run(self, fn, tasks):
        if self.jobs == 1 or len(tasks) <= 1:
            yield from SerialExecutor().run(fn, tasks)
            return
        pool = ProcessPoolExecutor(max_workers=min(self.jobs, len(tasks)))
        try:
            pending = {pool.submit(fn, t): i for i, t in enumerate(tasks)}
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    yield i, fut.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def make_executor(jobs: int | None, scheduler: str | None = None) -> Executor:
    """The local engine (serial for one job, else a process pool), or with a scheduler
    address the Dask cluster there (:mod:`executor_dask`)."""
    if scheduler:
        from .executor_dask import DaskExecutor

        return DaskExecutor(scheduler)
    return SerialExecutor() if jobs == 1 else ProcessExecutor(jobs)


def run_all(executor: Executor, fn: Callable, tasks: Iterable) -> list:
    tasks = list(tasks)
    out = [None] * len(tasks)
    for i, r in executor.run(fn, tasks):
        out[i] = r
    return out
