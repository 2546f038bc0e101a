"""Where runs execute: a local pool or Dask, both behind ``concurrent.futures.Executor``.

A backend is the executor, how many runs it should hold in flight (``slots``) and a
stop flag its workers can see (``is_set()``): a ``threading.Event`` for threads, a
manager event for processes, a ``distributed.Event`` for Dask. The core never imports
dask; only ``open_backend`` for ``kind: dask`` does, and a missing extra says how to
install it.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import threading
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass
from multiprocessing.managers import SyncManager
from typing import Any, Protocol

from orchestrator.errors import ConfigError, MissingExtraError
from orchestrator.run.supervise import set_parent_death_signal
from orchestrator.workflow.configs import ExecutorConfig

log = logging.getLogger(__name__)

DASK_HINT = "install the dask extra: pip install 'demcal[dask]'"

#: executor.cluster -> (module, class) of the cluster it builds.
CLUSTERS = {
    "local": ("distributed", "LocalCluster"),
    "slurm": ("dask_jobqueue", "SLURMCluster"),
    "pbs": ("dask_jobqueue", "PBSCluster"),
    "sge": ("dask_jobqueue", "SGECluster"),
    "lsf": ("dask_jobqueue", "LSFCluster"),
    "htcondor": ("dask_jobqueue", "HTCondorCluster"),
    "moab": ("dask_jobqueue", "MoabCluster"),
    "oar": ("dask_jobqueue", "OARCluster"),
}


class StopFlag(Protocol):
    def is_set(self) -> bool: ...

    def set(self) -> None: ...

    def wait(self, timeout: float | None = None) -> bool: ...


@dataclass
class Backend:
    executor: Executor
    slots: int
    stop: StopFlag
    description: str


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def open_backend(config: ExecutorConfig) -> Iterator[Backend]:
    """The executor ``config`` describes, shut down (its workers ended) on exit."""
    opener = _local if config.kind == "local" else _dask
    with opener(config) as backend:
        log.info("executor: %s, %d run(s) in flight", backend.description, backend.slots)
        yield backend


@contextlib.contextmanager
def _local(config: ExecutorConfig) -> Iterator[Backend]:
    workers = config.workers or cores()
    if (config.pool or "thread") == "thread":
        with ThreadPoolExecutor(workers, thread_name_prefix="demcal-run") as pool:
            yield Backend(pool, workers, threading.Event(), f"local, {workers} thread(s)")
        return
    # Ctrl-C reaches every process of the terminal's group: the workers and the manager
    # ignore it and let the launcher stop them through the event, ending their engines.
    context = multiprocessing.get_context("spawn")
    manager = SyncManager(ctx=context)
    manager.start(_ignore_sigint)
    try:
        with ProcessPoolExecutor(workers, context, initializer=_ignore_sigint) as pool:
            yield Backend(pool, workers, manager.Event(), f"local, {workers} process(es)")
    finally:
        manager.shutdown()


def _ignore_sigint() -> None:
    """A pool worker process: Ctrl-C is the launcher's to handle, and the worker (with
    the engine it runs, see ``run.supervise``) ends when the launcher dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    set_parent_death_signal()


class DaskStop:
    """A stop flag shared through the Dask scheduler; pickles as its name alone."""

    def __init__(self, name: str):
        self.name = name

    def _event(self):
        from distributed import Event

        return Event(self.name)

    def is_set(self) -> bool:
        return self._event().is_set()

    def set(self) -> None:
        self._event().set()

    def wait(self, timeout: float | None = None) -> bool:
        return self._event().wait(timeout)

    def __reduce__(self):
        return (DaskStop, (self.name,))


def _import(module: str, name: str) -> Any:
    try:
        imported = __import__(module, fromlist=[name])
    except ImportError as exc:
        raise MissingExtraError(
            f"executor.kind=dask needs {module} ({exc.name} is missing); {DASK_HINT}"
        ) from None
    return getattr(imported, name)


@contextlib.contextmanager
def _dask(config: ExecutorConfig) -> Iterator[Backend]:
    import uuid

    client_class = _import("distributed", "Client")
    with contextlib.ExitStack() as stack:
        if config.scheduler is not None:
            client = stack.enter_context(client_class(config.scheduler))
            where = f"dask scheduler {config.scheduler}"
        else:
            kind = config.cluster or "local"
            cluster = stack.enter_context(_cluster(kind, config))
            client = stack.enter_context(client_class(cluster))
            where = f"dask {kind} cluster"
        slots = config.workers or _threads(client)
        stop = DaskStop(f"demcal-stop-{uuid.uuid4().hex}")
        executor = client.get_executor(pure=False)
        try:
            yield Backend(executor, slots, stop, f"{where}, {slots} slot(s)")
        finally:
            executor.shutdown(wait=False)


def _cluster(kind: str, config: ExecutorConfig):
    module, name = CLUSTERS[kind]
    cluster_class = _import(module, name)
    kwargs = dict(config.cluster_kwargs)
    if kind == "local":
        kwargs.setdefault("n_workers", config.workers or cores())
        kwargs.setdefault("threads_per_worker", 1)
        kwargs.setdefault("dashboard_address", ":0")  # a free port, never a clash
    try:
        cluster = cluster_class(**kwargs)
    except TypeError as exc:
        raise ConfigError(
            f"executor.cluster_kwargs: {name} refuses them: {exc}", field="executor.cluster_kwargs"
        ) from None
    if kind != "local":
        cluster.scale(config.workers)
    return cluster


def _threads(client) -> int:
    client.wait_for_workers(1, timeout=300)
    return max(1, sum(client.nthreads().values()))
