"""Dask plugins that close the HTTP server Dask's scheduler and workers start whatever
their options, for the sweep's private local cluster (:mod:`.cluster`): the servers are
started with no pages and these stop them listening. A worker plugin runs again on every
worker that joins, so a worker that a nanny restarts is closed too."""

from __future__ import annotations

from distributed import Scheduler, Worker
from distributed.diagnostics.plugin import SchedulerPlugin, WorkerPlugin


class NoWorkerHTTP(WorkerPlugin):
    """Stops the worker's HTTP server."""

    name = "swarmforage-no-worker-http"

    def setup(self, worker: Worker) -> None:
        worker.http_server.stop()


class NoSchedulerHTTP(SchedulerPlugin):
    """Stops the scheduler's HTTP server."""

    name = "swarmforage-no-scheduler-http"

    async def start(self, scheduler: Scheduler) -> None:
        scheduler.http_server.stop()
