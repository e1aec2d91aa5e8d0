"""The Dask cluster a sweep runs on: a local one started for it, or a running scheduler.

The local cluster is reachable only by the sweep's own process: every server of it listens
on loopback, its comms are TLS with a throwaway self-signed certificate held in memory
(:meth:`distributed.security.Security.temporary`), so another local process cannot connect
a client and run code in the sweep's workers, and it serves no HTTP at all (Dask's
scheduler and workers start an HTTP server each whatever the options: the sweep gives them
no pages and closes them as they start) unless a dashboard is asked for, which listens on
127.0.0.1 only.

A running scheduler is the user's: it is reached as given (TLS if the address is
``tls://`` with :func:`tls_security`'s files). It must be trusted: results come back from
its workers pickled, and unpickling runs code.
"""

from __future__ import annotations

import ast
import logging
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import ConfigError

if TYPE_CHECKING:
    from distributed import Client
    from distributed.security import Security

#: Seconds to wait for a running scheduler to answer before giving up.
CONNECT_TIMEOUT = 20
#: What one local worker process takes, measured (docs/sweeps.md): 165 MiB idle, 300 MiB
#: after a batch of 64 trials of 20 robots.
WORKER_MEMORY = 300 * 2**20
#: Worker processes per core beyond which a local cluster only adds contention.
WORKERS_PER_CORE = 4


class UnguardedMain(RuntimeError):
    """A local sweep started from the top level of a script without the ``__main__``
    guard: its worker processes would import the script, and start the sweep, again."""


def check_workers(workers: int) -> None:
    """Refuse a local cluster of more worker processes than the cores can use or the
    free memory can hold (each process is a whole Python with the simulator loaded)."""
    import psutil
    cores = os.cpu_count() or 1
    available = psutil.virtual_memory().available
    most = max(1, min(cores * WORKERS_PER_CORE, available // WORKER_MEMORY))
    if not 1 <= workers <= most:
        need = workers * WORKER_MEMORY / 2**30
        raise ConfigError("workers", f"{workers} is out of range: {workers} worker processes "
                          f"need about {need:.1f} GiB ({WORKER_MEMORY / 2**20:.0f} MiB each), "
                          f"{available / 2**30:.1f} GiB is available, on {cores} cores",
                          allowed=f"1 <= value <= {most}", source="--workers")


def check_main_guard() -> None:
    """Raise :class:`UnguardedMain` when called (through the sweep) from the top level of
    the ``__main__`` script outside ``if __name__ == "__main__":``: Dask starts worker
    processes by spawning, and each imports that script again, which would start the
    sweep in every worker ("Nanny failed to start" is all Dask says)."""
    main = sys.modules.get("__main__")
    script = getattr(main, "__file__", None)
    frame = sys._getframe()
    while frame is not None and not (frame.f_globals is getattr(main, "__dict__", None)
                                     and frame.f_code.co_name == "<module>"):
        frame = frame.f_back
    if script is None or frame is None:
        return  # not run from a script's top level (an interactive session, a thread)
    try:
        tree = ast.parse(Path(script).read_text(encoding="utf-8"), script)
    except (OSError, SyntaxError, ValueError):
        return
    line = frame.f_lineno
    if not any(isinstance(node, ast.If) and _is_main_test(node.test) and node.body
               and node.body[0].lineno <= line <= node.body[-1].end_lineno
               for node in ast.walk(tree)):
        raise UnguardedMain(f"{script}:{line} starts a sweep on a local cluster outside "
                            "`if __name__ == \"__main__\":`; its worker processes import the "
                            "script again: put the sweep under that guard (docs/sweeps.md)")


def _is_main_test(test: ast.expr) -> bool:
    """Whether ``test`` is ``__name__ == "__main__"`` (either way round)."""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1
            and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = {ast.dump(test.left), ast.dump(test.comparators[0])}
    return sides == {ast.dump(ast.Name("__name__", ast.Load())),
                     ast.dump(ast.Constant("__main__"))}


def tls_security(ca_file: str | None, cert: str | None, key: str | None) -> Security | None:
    """The client's TLS credentials for a ``tls://`` scheduler (the files its ``dask
    scheduler --tls-ca-file --tls-cert --tls-key`` was given, or a client pair signed by
    the same CA); None without any."""
    if ca_file is None and cert is None and key is None:
        return None
    if ca_file is None or cert is None:
        raise ConfigError("tls", "needs both a CA file and a certificate",
                          allowed="--tls-ca-file and --tls-cert (and --tls-key unless the key "
                                  "is in the certificate file)",
                          source="--tls-cert" if cert is None else "--tls-ca-file")
    from distributed.security import Security
    return Security(tls_ca_file=ca_file, tls_client_cert=cert, tls_client_key=key,
                    require_encryption=True)


@contextmanager
def dask_client(scheduler: str | None, workers: int, *, dashboard: bool = False,
                security: Security | None = None) -> Iterator[Client]:
    """A client of the scheduler at address ``scheduler`` (with ``security``, its TLS
    credentials), or of a private local cluster (module docstring) of ``workers``
    processes with one thread each (the core is vectorised numpy: threads would contend
    for the GIL), shut down on exit; ``dashboard``: the local scheduler serves Dask's
    dashboard on 127.0.0.1."""
    if scheduler is None and security is not None:
        raise ConfigError("tls", "credentials are for a running scheduler; the local cluster "
                          "makes its own", allowed="--tls-* options with a tls:// --scheduler",
                          source="--tls-cert")
    if scheduler is None:
        with _local_client(workers, dashboard) as client:
            yield client
        return
    _check_address(scheduler, security)
    from distributed import Client  # Dask loads only to run a sweep
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT, security=security)
    except (OSError, ValueError) as err:
        raise ConfigError("scheduler", f"no Dask scheduler answered at {scheduler} ({err})",
                          allowed="the address a running `dask scheduler` prints, e.g. "
                                  "tcp://10.0.0.5:8786", source="--scheduler") from None
    with client:
        yield client


def _check_address(scheduler: str, security: Security | None) -> None:
    """TLS credentials go with a ``tls://`` address and the other way round."""
    if scheduler.startswith("tls://") and security is None:
        raise ConfigError("scheduler", f"{scheduler} is a TLS scheduler but no credentials "
                          "were given", allowed="--tls-ca-file and --tls-cert with a tls:// "
                                                "address", source="--scheduler")
    if security is not None and not scheduler.startswith("tls://"):
        raise ConfigError("scheduler", f"{scheduler} is not a tls:// address but TLS "
                          "credentials were given", allowed="tls://HOST:PORT with "
                                                            "--tls-ca-file and --tls-cert",
                          source="--scheduler")


@contextmanager
def _local_client(workers: int, dashboard: bool) -> Iterator[Client]:
    import dask
    from distributed import Client, LocalCluster

    from .nohttp import NoSchedulerHTTP, NoWorkerHTTP
    check_main_guard()
    check_workers(workers)
    pages = {"distributed.worker.http.routes": []}
    if not dashboard:
        pages["distributed.scheduler.http.routes"] = []
    with dask.config.set(pages):
        # Its workers' own logs stay quiet: the sweep reports failures itself, with the cell.
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", security=True,
                               dashboard_address="127.0.0.1:0" if dashboard else None,
                               # the page-less server on a free port, not the taken 8787
                               scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                               silence_logs=logging.CRITICAL)
    with cluster, Client(cluster) as client:
        client.register_plugin(NoWorkerHTTP())  # also runs on a worker that restarts
        if not dashboard:
            client.register_plugin(NoSchedulerHTTP())
        yield client

