"""A ``dask.distributed`` engine with the :mod:`executor` interface (docs/dask.md).

``DaskExecutor(address).run(fn, tasks)`` sends every task (one chart curve) to an existing Dask
cluster and yields ``(index, result)`` as they finish, like the local process pool. The
workers need the same flexcrane version installed (they import ``fn`` by name). Ctrl-C (or
any error) cancels the submitted tasks and closes the connection. dask is an optional
dependency (``pip install '.[cluster]'``).
"""
from __future__ import annotations

import uuid

ENV_SCHEDULER = "FLEXCRANE_SCHEDULER"
CONNECT_TIMEOUT_S = 10


class ExecutorError(RuntimeError):
    """The engine cannot run the tasks (no dask, no scheduler); the message says what to try."""


class DaskExecutor:
    """Runs the tasks on the Dask cluster whose scheduler listens at ``address``."""

    def __init__(self, address: str):
        self.address = address

    def _client(self):
        try:
            from distributed import Client
        except ImportError:
            raise ExecutorError(f"--scheduler {self.address}: dask.distributed is not installed; "
                                f"pip install 'flexcrane[cluster]' (or drop --scheduler / "
                                f"{ENV_SCHEDULER} to use the local process pool)") from None
        try:
            return Client(self.address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            raise ExecutorError(f"--scheduler {self.address}: cannot connect to the Dask scheduler "
                                f"({type(exc).__name__}: {exc}); start one with 'dask scheduler' "
                                f"and workers with 'dask worker {self.address}', or drop "
                                f"--scheduler / {ENV_SCHEDULER}") from None

    def run(self, fn, tasks):
        from distributed import as_completed

        client = self._client()
        futures = []
        try:
            run_id = uuid.uuid4().hex[:8]
            futures = [client.submit(fn, t, key=f"flexcrane-{run_id}-{i}", pure=False)
                       for i, t in enumerate(tasks)]
            index = {f.key: i for i, f in enumerate(futures)}
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            if futures:
                client.cancel(futures)
            client.close()
