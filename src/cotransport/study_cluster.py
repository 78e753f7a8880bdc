"""The sweep's own local cluster: single-threaded worker processes that never run the
caller's `__main__`.

`dask.distributed.LocalCluster(processes=True)` starts its workers with
multiprocessing's spawn method, which imports the calling script again in every worker:
a script that calls `cotransport.sweep(...)` at its top level (no
`if __name__ == "__main__":` guard) then starts a sweep inside each worker and dies with
"An attempt has been made to start a new process before the current process has finished
its bootstrapping phase". Here the scheduler runs in the calling process (as
LocalCluster's does) and each worker is a fresh interpreter,
`python -m distributed.cli.dask_spec` running a `Nanny` (which restarts its worker if a
run kills it): nothing of the caller's main module is imported, so a plain script, a
notebook and `cotransport sweep` all work the same.

Each worker runs in its own session (process group), so Ctrl-C in a terminal reaches
the calling process alone, which stops the sweep and closes the cluster; the workers'
own log lines go to a temporary file, quoted when a worker fails to start. The runs are
CPU-bound Python: one thread per worker process, one process per core
(docs/decisions.md, "Sweeps, studies and seeds").

Requires the `study` extra (dask, distributed); `cotransport.study` imports this module
only when a sweep starts its own cluster.
"""

from __future__ import annotations

import asyncio
import atexit
import contextlib
import json
import logging
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import IO, Any

from distributed import Scheduler, WorkerPlugin
from distributed.deploy.spec import ProcessInterface, SpecCluster
from distributed.worker_memory import parse_memory_limit

#: Seconds `start_cluster` waits for every worker to join the scheduler.
START_TIMEOUT_S = 120.0
#: Seconds a worker group has to exit after SIGTERM before it is killed.
CLOSE_GRACE_S = 3.0

_logger = logging.getLogger(__name__)
_LIVE: set[int] = set()  # the process groups of workers not yet closed


def _kill_group(pgid: int, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pgid, sig)


@atexit.register
def _kill_leftovers() -> None:
    """Workers of a cluster the caller never closed (an exception, an interrupt during
    the start) go with the calling process, not after it."""
    for pgid in list(_LIVE):
        _kill_group(pgid, signal.SIGKILL)
        _LIVE.discard(pgid)


def _worker_env() -> dict[str, str]:
    """The calling process's environment, with its own import folders first on
    PYTHONPATH (as spawn passed `sys.path`): the folder this cotransport was imported from
    when it is a source tree, and the caller's folders (the script's, the notebook's, an
    added `sys.path` entry), so that the workers run the same code and import the
    modules the caller's plugins live in. Folders of the interpreter and of installed
    packages are the workers' own already."""
    env = dict(os.environ)
    system = {Path(p).resolve() for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}

    def own(folder: str) -> bool:
        path = Path(folder or ".").resolve()
        return (path.is_dir() and path.name not in ("site-packages", "dist-packages")
                and not any(path == s or s in path.parents for s in system))

    here = str(Path(__file__).resolve().parents[1])
    parts = [p for p in (here, *[str(Path(q or ".").resolve()) for q in sys.path]) if own(p)]
    parts += [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    if parts:
        env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(parts))
    return env


class WorkerProcess(ProcessInterface):
    """One worker: a `distributed.Nanny` with one thread, in a process of its own session."""

    def __init__(self, scheduler: str, name: str | int | None = None, *,
                 memory_limit: int | str = "auto", log: IO[bytes] | None = None) -> None:
        super().__init__(scheduler=scheduler, name=name)
        self.scheduler = scheduler
        self.name = name
        self.memory_limit = memory_limit
        self.log = log
        self.process: subprocess.Popen[bytes] | None = None

    async def start(self) -> None:
        opts = {"name": self.name, "nthreads": 1, "memory_limit": self.memory_limit,
                "host": "127.0.0.1", "dashboard": False, "silence_logs": logging.ERROR}
        cmd = [sys.executable, "-m", "distributed.cli.dask_spec", self.scheduler,
               "--spec", json.dumps({"cls": "distributed.Nanny", "opts": opts})]
        self.process = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=self.log or subprocess.DEVNULL,
            stderr=self.log or subprocess.DEVNULL, env=_worker_env(),
            start_new_session=True)  # Ctrl-C in the terminal does not reach it
        _LIVE.add(self.process.pid)
        await super().start()

    async def close(self) -> None:
        proc = self.process
        if proc is not None:
            if proc.poll() is None:
                _kill_group(proc.pid, signal.SIGTERM)  # the Nanny and its worker close
                for _ in range(int(CLOSE_GRACE_S / 0.05)):
                    if proc.poll() is not None:
                        break
                    await asyncio.sleep(0.05)
            _kill_group(proc.pid, signal.SIGKILL)  # whatever is left of the group
            proc.wait()
            _LIVE.discard(proc.pid)
            self.process = None
        await super().close()


class SweepCluster(SpecCluster):
    """A scheduler in this process and `n_workers` `WorkerProcess`es."""

    def __init__(self, n_workers: int) -> None:
        self._worker_log = tempfile.TemporaryFile(prefix="cotransport-workers-")  # noqa: SIM115
        worker = {"cls": WorkerProcess,
                  "options": {"memory_limit": parse_memory_limit("auto", 1, n_workers,
                                                                logger=_logger),
                              "log": self._worker_log}}
        scheduler = {"cls": Scheduler, "options": {"host": "127.0.0.1", "port": 0,
                                                   "dashboard": False}}
        super().__init__(workers={i: worker for i in range(n_workers)}, scheduler=scheduler,
                         worker=worker, silence_logs=logging.ERROR, name="cotransport")

    def log_tail(self, chars: int = 600) -> str:
        """The end of what the workers wrote (their errors), on one line."""
        try:
            self._worker_log.flush()
            self._worker_log.seek(0)
            text = self._worker_log.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""
        return " ".join(text[-chars:].split())

    async def _close(self) -> None:
        try:
            await super()._close()
        finally:
            self._worker_log.close()


class Plugins(WorkerPlugin):
    """The assigners and tasks the calling process has registered beyond the built-in
    ones, registered on every worker, a restarted one too (the workers never import the
    calling script, where a plugin class may live)."""

    name = "cotransport-plugins"

    def __init__(self, assigners: list[type[Any]], tasks: list[type[Any]]) -> None:
        self.assigners = assigners
        self.tasks = tasks

    def setup(self, worker: Any) -> None:
        from cotransport.study import _register_plugins

        _register_plugins(self.assigners, self.tasks)


def start_cluster(n_workers: int) -> tuple[Any, SweepCluster]:
    """A client of a new `SweepCluster`, once every worker has joined (RuntimeError with
    the workers' own words when they do not within `START_TIMEOUT_S`)."""
    from dask.distributed import Client

    cluster = SweepCluster(n_workers)
    try:
        client = Client(cluster)
        try:
            client.wait_for_workers(n_workers, timeout=START_TIMEOUT_S)
        except Exception:
            client.close()
            raise
    except BaseException as exc:
        tail = cluster.log_tail()
        cluster.close()
        if isinstance(exc, Exception):
            raise RuntimeError(f"the sweep's {n_workers} local workers did not start"
                               + (f": {tail}" if tail else "")) from exc
        raise
    return client, cluster
