"""The Dask engine of a study: one trial is one task (``trial.run_case``) on a worker.

Embedded (default): a ``LocalCluster`` of N single-threaded worker processes whose scheduler,
nannies and workers listen on 127.0.0.1 only, dashboard off (``dashboard`` gives a loopback
address for it). ``scheduler``: a running cluster (``dask scheduler`` / ``dask worker``,
dask-jobqueue, Kubernetes), reached with Dask's TLS security when certificates are given.
A Dask scheduler runs whatever code a client sends it: an open scheduler port is remote code
execution for anyone who reaches it.

The embedded cluster runs with ``QUIET``: Dask's periodic housekeeping (event-loop ticks every
20 ms, a worker's statistical profiler every 10 ms, memory and system monitors) took 3 % of a
core per process on an idle cluster of two workers (scheduler and nannies in this process, 3.4 %;
each worker 3.1 %), CPU that trials on a 2-core machine compete for; with ``QUIET`` 0.9 % and
0.3 %. Every worker imports the trial's modules once on start (``warm_up``) instead of in its
first trial's task.

A task whose worker dies is run again elsewhere by the scheduler (up to its
``distributed.scheduler.allowed-failures``); one whose function raises is retried ``RETRIES``
times; a task that still fails comes back as a ``failed`` record with the reason.
"""
from __future__ import annotations

import logging
import os
import sys
import time
from typing import Callable, Iterator, Optional

RETRIES = 2
"""Retries of a task whose function raised (a trial's own failures are records, not errors)."""


QUIET = {
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.worker.profile.enabled": False,
    # a worker holds only the trial it runs; the sweep's one extra waits at the scheduler for
    # whichever worker frees first (at 1.1, the default, a worker took 2 and its neighbour
    # could idle through the last trial)
    "distributed.scheduler.worker-saturation": 1.0,
}
"""Dask configuration of the embedded cluster (its scheduler, nannies and workers)."""


def warm_up() -> None:
    """Import what a trial needs (2.5 s on the 2-core VM), once per worker process."""
    from . import trial  # noqa: F401  (the runner, the laws, Pinocchio, MuJoCo)


def security_of(ca_file: Optional[str], cert: Optional[str], key: Optional[str]):
    """Dask TLS ``Security`` of the client from the three files (all or none), else None
    (then Dask's own configuration applies, e.g. distributed.comm.tls.* in a config file)."""
    given = [v for v in (ca_file, cert, key) if v]
    if not given:
        return None
    if len(given) != 3:
        raise ValueError("--tls-ca-file, --tls-cert and --tls-key go together")
    from distributed.security import Security
    return Security(tls_ca_file=ca_file, tls_client_cert=cert, tls_client_key=key,
                    require_encryption=True)


class Engine:
    """A Dask client on an embedded or a given cluster (a context manager)."""

    def __init__(self, workers: Optional[int] = None, scheduler: Optional[str] = None,
                 security=None, dashboard: Optional[str] = None):
        if workers is not None and scheduler is not None:
            raise ValueError("give --workers or --scheduler, not both")
        self.workers, self.scheduler, self.security = workers, scheduler, security
        self.dashboard = dashboard
        self.cluster = self.client = self._config = None

    def __enter__(self) -> "Engine":
        try:
            self._open()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _open(self) -> None:
        import dask
        from distributed import Client, LocalCluster
        if self.scheduler is None:
            self._config = dask.config.set(QUIET)  # read by each server as it starts
            n = self.workers or os.cpu_count() or 1
            self.cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                protocol="tcp://", dashboard_address=self.dashboard,
                worker_dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            kwargs = {"security": self.security} if self.security is not None else {}
            try:
                self.client = Client(self.scheduler, timeout=60, **kwargs)
            except (OSError, TypeError, ValueError) as err:  # TimeoutError is an OSError
                hint = (" (a tls:// scheduler needs --tls-ca-file, --tls-cert and --tls-key or "
                        "a Dask TLS configuration)" if self.scheduler.startswith("tls://")
                        and self.security is None else "")
                raise ConnectionError(f"cannot connect to the scheduler {self.scheduler}: "
                                      f"{type(err).__name__}: {err}{hint}") from None
        self.client.run(warm_up)

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        if self._config is not None:
            self._config.__exit__(None, None, None)
        self.cluster = self.client = self._config = None

    def worker_addresses(self) -> list[str]:
        return sorted(self.client.scheduler_info()["workers"])

    def capacity(self) -> int:
        """Trials kept in flight: one per worker thread (at least one)."""
        info = self.client.scheduler_info()["workers"].values()
        return max(1, sum(w.get("nthreads", 1) for w in info))

    def submit(self, function: Callable, *args, key: str):
        return self.client.submit(function, *args, key=key, pure=False, retries=RETRIES)

    def completed(self, futures) -> Iterator:
        """(future, record) as they complete; more futures may be added with ``add``."""
        from distributed import as_completed
        self._completed = as_completed(futures)
        for future in self._completed:
            try:
                yield future, future.result()
            except Exception as err:  # KilledWorker after the allowed failures, or retries spent
                yield future, {"status": "failed", "reason": f"{type(err).__name__}: {err}",
                               "worker": "", "objective": None, "wall_s": 0.0, "cpu_s": 0.0}

    def add(self, future) -> None:
        self._completed.add(future)

    def cancel(self, futures) -> None:
        self.client.cancel(list(futures))


class Progress:
    """Trials done of total, best so far and ETA: a tqdm bar on a terminal, else a plain
    line every ``every`` trials (and at the end)."""

    def __init__(self, total: int, done: int, label: str, stream=None):
        self.stream = stream or sys.stderr
        self.total, self.done, self.label = total, done, label
        self.best: Optional[float] = None
        self.t0, self.start_done = time.monotonic(), done
        self.every = max(1, total // 10)
        self.bar = None
        if self.stream.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=done, desc=label, file=self.stream,
                            unit="trial", dynamic_ncols=True)

    def update(self, objective: Optional[float]) -> None:
        self.done += 1
        if objective is not None and (self.best is None or objective < self.best):
            self.best = objective
        best = "-" if self.best is None else f"{self.best:.6g}"
        if self.bar is not None:
            self.bar.set_postfix_str(f"best {best}")
            self.bar.update(1)
            return
        if self.done % self.every == 0 or self.done == self.total:
            rate = (self.done - self.start_done) / max(1e-9, time.monotonic() - self.t0)
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            print(f"{self.label}: {self.done}/{self.total} trials, best {best}, "
                  f"ETA {eta:.0f} s", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
