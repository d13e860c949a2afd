"""Where the samples of a study are evaluated: in this process, on local processes, or on a Dask cluster.

Every executor runs the same picklable task on the same batches of ``(index, values)`` and hands each
finished batch to ``on_batch`` as it completes; the study sorts the samples by index, so the result does not
depend on the executor, the number of workers or the order batches finish in (each sample is a function of
its values alone: :func:`reactionboom.robust.evaluate.evaluate_sample`).

* serial (``workers`` ``None`` or 1, no scheduler): in this process, in order;
* local processes (``workers=N``): :class:`concurrent.futures.ProcessPoolExecutor`, one task per batch;
* Dask (``scheduler="tcp://host:8786"``, or ``client=`` a :class:`dask.distributed.Client`): the optional
  extra ``pip install "reactionboom[cluster]"``.  A scheduler that cannot be reached within
  :data:`CONNECT_TIMEOUT` seconds is a one-line :class:`~reactionboom.errors.ReactionBoomError` naming it.

Ctrl-C (``KeyboardInterrupt``) cancels the batches not started and is raised again after the batches
finished so far were handed to ``on_batch`` (the study has written them to its results file).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..errors import ParameterError, ReactionBoomError

#: Seconds to wait for a Dask scheduler before giving up.
CONNECT_TIMEOUT = 10.0


def batches_of(items: Sequence, size: int) -> list[list]:
    """``items`` in consecutive batches of ``size`` (the last one shorter)."""
    return [list(items[i:i + size]) for i in range(0, len(items), size)]


def default_batch_size(n: int, workers: int) -> int:
    """About four batches per worker, at most 64 samples each (a finished batch is what Ctrl-C keeps)."""
    return max(1, min(64, math.ceil(n / (4 * max(1, workers)))))


def check_workers(workers) -> int:
    if workers is None:
        return 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be a positive integer, got {workers!r}")
    return workers


def connect(scheduler: str, *, timeout: float = CONNECT_TIMEOUT):
    """A :class:`dask.distributed.Client` of the scheduler at ``scheduler`` (one-line error if unreachable)."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise ReactionBoomError("--scheduler needs dask.distributed: pip install \"reactionboom[cluster]\"") from None
    try:
        return Client(scheduler, timeout=f"{timeout:g}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ReactionBoomError(f"cannot reach the Dask scheduler at {scheduler!r} within {timeout:g} s "
                                f"({reason})") from None


def run_batches(task: Callable, batches: list, on_batch: Callable, *, workers: int | None = None,
                scheduler: str | None = None, client=None) -> None:
    """Run ``task(batch)`` on every batch, calling ``on_batch(task(batch))`` as each finishes (module docstring)."""
    workers = check_workers(workers)
    if scheduler is not None or client is not None:
        _run_dask(task, batches, on_batch, scheduler, client)
    elif workers == 1:
        for batch in batches:
            on_batch(task(batch))
    else:
        _run_processes(task, batches, on_batch, workers)


def _ignore_interrupt() -> None:
    """Worker processes leave Ctrl-C to the parent, which cancels what has not started and keeps the rest."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_processes(task, batches, on_batch, workers: int) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=min(workers, max(1, len(batches))), initializer=_ignore_interrupt)
    try:
        futures = [pool.submit(task, batch) for batch in batches]
        for future in as_completed(futures):
            on_batch(future.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_dask(task, batches, on_batch, scheduler, client) -> None:
    own = client is None
    if own:
        client = connect(scheduler)
    try:
        from dask.distributed import as_completed

        futures = client.map(task, batches, pure=False)
        try:
            # as_completed finds its client through the current one: ours (made with set_as_default=False)
            with client.as_current():
                for future in as_completed(futures):
                    on_batch(future.result())
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own:
            client.close()
