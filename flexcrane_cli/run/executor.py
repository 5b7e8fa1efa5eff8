"""A small executor interface for running independent simulation tasks.

``Executor.run(fn, tasks, while_waiting=None)`` yields ``(index, result)`` as tasks finish;
``while_waiting`` (if given) is called once in this process while the tasks run elsewhere, after
all of them are handed out (the serial engine, which runs them here, calls it after the last).
Serial and process-pool engines are provided; another engine (a cluster queue, threads) only
needs the same method. Results never depend on the engine: each task is a pure function of its
inputs.

Process pool and signals: workers ignore SIGINT (Ctrl-C reaches the whole process group; the
parent decides), and each runs a watchdog that ends it when its parent is gone (SIGKILL of the
parent). When the parent stops early (Ctrl-C, SIGTERM -- the CLI turns it into
KeyboardInterrupt --, an error), it terminates its workers instead of waiting for them, so no
worker outlives the run.
"""
from __future__ import annotations

import os
import signal
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterable, Iterator, Protocol

#: Seconds between a worker's checks that its parent is still alive.
PARENT_POLL_S = 1.0


class Executor(Protocol):
    def run(self, fn: Callable, tasks: list,
            while_waiting: Callable[[], None] | None = None) -> Iterator[tuple[int, object]]: ...


class SerialExecutor:
    """Runs the tasks one after the other in this process."""

    def run(self, fn, tasks, while_waiting=None):
        for i, task in enumerate(tasks):
            yield i, fn(task)
        if while_waiting is not None:
            while_waiting()


class WorkerDied(RuntimeError):
    """A worker process died while it ran task ``index`` (killed by a signal, e.g. SIGKILL from
    the system's out-of-memory killer, or exited): the pool cannot go on."""

    def __init__(self, index: int, exitcode: int | None) -> None:
        if exitcode is not None and exitcode < 0:
            try:
                how = f"killed by signal {-exitcode} ({signal.Signals(-exitcode).name})"
            except ValueError:
                how = f"killed by signal {-exitcode}"
        else:
            how = f"exited with status {exitcode}" if exitcode is not None else "vanished"
        hint = (": the system's out-of-memory killer sends SIGKILL when memory runs out"
                if exitcode == -signal.SIGKILL else "")
        super().__init__(f"the worker process computing it died ({how}{hint}); nothing was "
                         f"written: try --jobs 1 (one curve in memory at a time) or free memory")
        self.index, self.exitcode = index, exitcode


_STARTED = None  # in a worker: the shared array of the pids that started each task


def _worker_init(parent_pid: int, started=None) -> None:
    """In each worker: leave SIGINT to the parent, default SIGTERM, exit if orphaned."""
    global _STARTED
    _STARTED = started
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

    def watchdog():
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watchdog, daemon=True, name="parent-watchdog").start()


class ProcessExecutor:
    """Runs the tasks in a pool of worker processes (one per core by default)."""

    def __init__(self, jobs: int | None = None):
        self.jobs = max(1, jobs or os.cpu_count() or 1)

    def run(self, fn, tasks, while_waiting=None):
        if self.jobs == 1 or len(tasks) <= 1:
            yield from SerialExecutor().run(fn, tasks, while_waiting)
            return
        import multiprocessing

        started = multiprocessing.get_context().Array("l", len(tasks), lock=False)
        pool = ProcessPoolExecutor(max_workers=min(self.jobs, len(tasks)), initializer=_worker_init,
                                   initargs=(os.getpid(), started))
        finished = False
        try:
            pending = {pool.submit(_tracked, fn, i, t): i for i, t in enumerate(tasks)}
            if while_waiting is not None:  # the workers are forked and busy: the caller's turn
                while_waiting()
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = pending.pop(fut)
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        raise _which_died(pool, started) from None
                    yield i, result
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:
                _terminate(pool)


def _tracked(fn, index: int, task):
    """Run ``fn(task)`` in a worker, its pid noted for task ``index`` while it runs."""
    if _STARTED is not None:
        _STARTED[index] = os.getpid()
    result = fn(task)
    if _STARTED is not None:
        _STARTED[index] = 0
    return result


def _which_died(pool: ProcessPoolExecutor, started) -> WorkerDied:
    """The task whose worker died first: the dead worker is the one not ended by the pool's own
    SIGTERM (it terminates the others once one is gone). The pool's manager thread reaps the
    workers after a break: their exit codes are read once it has ended. Joining them beside it
    raced it for the same waitpid, and the loser saw no exit code (ECHILD: None), so the curve
    was sometimes misnamed or the signal lost."""
    manager = getattr(pool, "_executor_manager_thread", None)
    if manager is not None:
        manager.join(timeout=10)
    procs = dict(getattr(pool, "_processes", None) or {})
    for p in procs.values():
        p.join(timeout=5)
    codes = {pid: p.exitcode for pid, p in procs.items()}
    dead = [pid for pid, code in codes.items() if code not in (None, -signal.SIGTERM)]
    for i, pid in enumerate(started):
        if pid and pid in dead:
            return WorkerDied(i, codes[pid])
    running = [i for i, pid in enumerate(started) if pid]
    return WorkerDied(running[0] if running else 0, codes.get(started[running[0]]) if running else None)


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel what has not started, kill the workers, reap them."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # already gone
            pass
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():  # pragma: no cover - SIGTERM is not ignored by workers
            p.kill()
            p.join(timeout=5)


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
