"""The engines that execute a sweep's runs: a local process pool (default) and Dask
distributed. Both call kinds.execute(task) in a worker and hand every result, as it arrives,
to on_result in this process (which writes the row). Stopping (SIGINT/SIGTERM, see Stop): the
first signal submits nothing more and waits for the runs in progress, whose rows are written;
a second one ends the pool's workers (their process groups: the workers and the node/plant
processes they started) at once. Finished rows are never lost: they were written already.
"""
from __future__ import annotations

import concurrent.futures as cf
import os
import signal
import sys
import time

from sil.sweep import kinds


class Stop:
    """SIGINT/SIGTERM while a sweep runs: count the signals (restores the handlers on exit)."""

    def __init__(self):
        self.count = 0
        self._old = {}

    def __enter__(self):
        for s in (signal.SIGINT, signal.SIGTERM):
            self._old[s] = signal.signal(s, self._on)
        return self

    def _on(self, signum, frame):
        self.count += 1
        if self.count == 1:
            sys.stderr.write(f"\nsil sweep: {signal.Signals(signum).name}: finishing the runs in "
                             "progress (again to stop at once); finished rows are kept\n")

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False


def _worker_init(experiment: str, mode: str):
    # a worker of its own process group: a terminal's ^C reaches the sweep, which decides;
    # the sweep can end the worker and what it started with one killpg
    os.setpgrp()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    kinds.warm_up(experiment, mode)


def run_local(tasks: list, jobs: int, on_result, stop: Stop, timing: dict = None) -> bool:
    """Runs tasks on a local process pool of `jobs` workers; True when all finished. timing
    (optional dict) receives start_s, the seconds until every worker was up (warmed up)."""
    if not tasks:
        return True
    t0 = time.monotonic()
    pool = cf.ProcessPoolExecutor(max_workers=jobs, initializer=_worker_init,
                                  initargs=(tasks[0]["experiment"], tasks[0]["mode"]))
    if timing is not None:  # start the workers now (else on the first submits)
        for f in [pool.submit(os.getpid) for _ in range(jobs)]:
            f.result()
        timing["start_s"] = time.monotonic() - t0
    futs = {pool.submit(kinds.execute, t): t for t in tasks}
    pending = set(futs)
    cancelled = False
    complete = True
    try:
        while pending:
            done, pending = cf.wait(pending, timeout=0.25, return_when=cf.FIRST_COMPLETED)
            for f in done:
                if f.cancelled():
                    complete = False
                    continue
                try:
                    res = f.result()
                except Exception as exc:  # noqa: BLE001 - a worker died (BrokenProcessPool)
                    res = _lost(futs[f], exc)
                on_result(futs[f], res)
            if stop.count >= 1 and not cancelled:
                cancelled = True
                complete = False
                for f in pending:
                    f.cancel()
            if stop.count >= 2:
                complete = False
                _kill_workers(pool)
                break
    finally:
        pool.shutdown(wait=stop.count < 2, cancel_futures=True)
    return complete and stop.count == 0


def _kill_workers(pool) -> None:
    for p in list(getattr(pool, "_processes", {}).values()):
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _lost(task: dict, exc: BaseException) -> dict:
    return {"status": "lost_worker", "exit_code": None, "mse": [], "wall_s": 0.0,
            "error": f"{type(exc).__name__}: {exc}".splitlines()[0][:300],
            "run_id": task["run_id"]}


def chunks(tasks: list, workers: int) -> list:
    """Groups of consecutive tasks for Dask: inproc runs (milliseconds each) go in groups of
    up to 32 (about 8 groups per worker), so that Dask's per-task cost is paid per group; SIL
    runs (seconds each) one by one."""
    if not tasks:
        return []
    if tasks[0]["mode"] != "inproc":
        return [[t] for t in tasks]
    size = max(1, min(32, len(tasks) // (8 * max(1, workers))))
    return [tasks[i:i + size] for i in range(0, len(tasks), size)]


# Dask's own periodic work, which competes with the lockstep SIL runs for the CPUs (a SIL run
# is latency-bound: node and plant wake each other every step): the event loops' health tick
# (every 20 ms in the scheduler, each nanny and each worker), the system and memory monitors
# (500 ms, 100 ms), the statistical profiler (10 ms), work stealing and the active memory
# manager. A sweep's tasks are long, independent and hold no data: none of these help it.
# Remote workers (`dask worker`) take the same settings from their environment
# (DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL=1s ...; README, Campaigns).
DASK_QUIET = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "5s",
    "distributed.scheduler.work-stealing": False,
    "distributed.scheduler.active-memory-manager.start": False,
}


def run_dask(tasks: list, jobs: int, on_result, stop: Stop, scheduler=None,
             timing: dict = None) -> bool:
    """Runs tasks on Dask distributed: the scheduler at `scheduler` (tcp://HOST:8786; workers
    started with `dask worker`), or a LocalCluster of `jobs` worker processes of one thread.
    Tasks go in groups (chunks()); a group's rows are written when it returns. A group whose
    worker is lost is retried twice by Dask, then its runs are written as lost_worker.
    timing (optional dict) receives start_s, the seconds until the cluster was ready."""
    t0 = time.monotonic()
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise RuntimeError(f"--engine dask needs the packages dask and distributed ({exc})") from None
    import dask
    dask.config.set(DASK_QUIET)  # (passed on to the LocalCluster's worker processes)
    cluster = None
    if scheduler:
        client = Client(scheduler, timeout=30)
    else:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                               dashboard_address=None, host="127.0.0.1", silence_logs=40,
                               memory_limit=0)
        client = Client(cluster)
    # every worker imports the kinds' modules and probes the namespace launcher once, before
    # the first run (a pool worker forked from this process has both already)
    if tasks:
        client.run(kinds.warm_up, tasks[0]["experiment"], tasks[0]["mode"])
    complete = True
    if timing is not None:
        timing["start_s"] = time.monotonic() - t0
    try:
        futs = {}
        workers = len(client.scheduler_info().get("workers", {})) or jobs
        for group in chunks(tasks, workers):
            f = client.submit(kinds.execute_many, group, key=f"navctl-runs-{group[0]['run_id']}",
                              pure=False, retries=2)
            futs[f.key] = (f, group)
        ac = as_completed([f for f, _ in futs.values()], with_results=False)
        left = set(futs)
        while left:
            if stop.count >= 1:
                complete = False
                client.cancel([futs[k][0] for k in left])
                break
            batch = ac.next_batch(block=False)
            if not batch:
                time.sleep(0.05)
                continue
            for f in batch:
                left.discard(f.key)
                group = futs[f.key][1]
                if f.status == "cancelled":
                    complete = False
                    continue
                try:
                    res = f.result()
                except Exception as exc:  # noqa: BLE001 - KilledWorker after the retries
                    res = [_lost(t, exc) for t in group]
                for t, r in zip(group, res):
                    on_result(t, r)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return complete and stop.count == 0
