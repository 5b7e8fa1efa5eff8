"""A ``dask.distributed`` engine with the :mod:`executor` interface (docs/dask.md).

``DaskExecutor(address).run(fn, tasks)`` sends every task (one chart curve) to an existing Dask
cluster and yields ``(index, result)`` as they finish, like the local process pool. The
workers need the same flexcrane version installed (they import ``fn`` by name). Ctrl-C (or
any error) cancels the submitted tasks and closes the connection. dask is an optional
dependency (``pip install '.[cluster]'``).
"""
from __future__ import annotations

import threading
import uuid

ENV_SCHEDULER = "FLEXCRANE_SCHEDULER"
CONNECT_TIMEOUT_S = 10
#: Seconds for the whole connection, handshake included: something that accepts the TCP
#: connection but does not speak the Dask protocol never answers (distributed then waits
#: forever); the client is made in a helper thread and abandoned after this.
HANDSHAKE_TIMEOUT_S = 20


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
        box: dict = {}

        def connect():
            try:
                box["client"] = Client(self.address, timeout=CONNECT_TIMEOUT_S)
            except BaseException as exc:  # handed to the caller below
                box["error"] = exc

        helper = threading.Thread(target=connect, daemon=True, name="dask-connect")
        helper.start()
        helper.join(HANDSHAKE_TIMEOUT_S)
        if helper.is_alive():
            raise ExecutorError(f"--scheduler {self.address}: no Dask scheduler answered within "
                                f"{HANDSHAKE_TIMEOUT_S:g} s (something accepts connections there "
                                f"but does not speak the Dask protocol); check the address and "
                                f"port of 'dask scheduler', or drop --scheduler / {ENV_SCHEDULER}")
        exc = box.get("error")
        if isinstance(exc, (OSError, TimeoutError, ValueError)):
            raise ExecutorError(f"--scheduler {self.address}: cannot connect to the Dask scheduler "
                                f"({type(exc).__name__}: {exc}); start one with 'dask scheduler' "
                                f"and workers with 'dask worker {self.address}', or drop "
                                f"--scheduler / {ENV_SCHEDULER}") from None
        if exc is not None:
            raise exc
        return box["client"]

    def run(self, fn, tasks, while_waiting=None):
        from distributed import as_completed

        client = self._client()
        futures = []
        try:
            run_id = uuid.uuid4().hex[:8]
            futures = [client.submit(fn, t, key=f"flexcrane-{run_id}-{i}", pure=False)
                       for i, t in enumerate(tasks)]
            index = {f.key: i for i, f in enumerate(futures)}
            if while_waiting is not None:  # the cluster has the tasks: the caller's turn
                while_waiting()
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            if futures:
                client.cancel(futures)
            client.close()
