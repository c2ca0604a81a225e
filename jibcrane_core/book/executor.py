"""One executor for the studies and the sweeps: a loop or a thread pool here, or tasks on a Dask
cluster."""

from __future__ import annotations

import concurrent.futures
import functools
import sys
import uuid

from tqdm.std import tqdm

__all__ = ["run_tasks", "progress_bar"]


def progress_bar(total, desc, enabled=True):
    """A tqdm bar on stderr counting ``total`` items (tqdm.auto would want ipywidgets)."""
    return tqdm(total=total, desc=desc, unit="pt", disable=not enabled, file=sys.stderr)


def run_tasks(fn, arguments, *, client=None, name="task", on_result=None, progress=None,
              threads=1):
    """``[fn(*args) for args in arguments]``, in order, in this process or on ``client``.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers).
    arguments : sequence of tuples
    client : distributed.Client, optional
        Run each call as one Dask task (``pure=False``). The scheduler re-runs the tasks a
        lost worker held, so a worker's death costs only its tasks.
    name : str
        Prefix of the task keys.
    on_result : callable, optional
        ``on_result(i, result)`` as each call finishes (in completion order).
    progress : tqdm bar, optional
        Advanced by one per finished call.
    threads : int
        Without ``client``: calls run at once in this process (``fn`` must release the GIL
        for most of its time to gain from more than one, as the compiled simulators do).

    Returns
    -------
    list
        The results in the order of ``arguments``. An exception of a call propagates (the
        other tasks are cancelled).
    """
    arguments = list(arguments)
    out = [None] * len(arguments)

    def finished(i, result):
        out[i] = result
        if on_result is not None:
            on_result(i, result)
        if progress is not None:
            progress.update(1)

    if client is None and threads <= 1:
        for i, args in enumerate(arguments):
            finished(i, fn(*args))
        return out
    if client is None:
        with concurrent.futures.ThreadPoolExecutor(threads) as pool:
            futures = {pool.submit(fn, *args): i for i, args in enumerate(arguments)}
            try:
                for fut in concurrent.futures.as_completed(futures):
                    finished(futures[fut], fut.result())
            except BaseException:
                for fut in futures:
                    fut.cancel()  # a failed call or Ctrl-C: stop what is queued
                raise
        return out
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]
    # the call as one opaque object: Dask would otherwise walk every nested argument
    futures = [client.submit(functools.partial(fn, *args), key=f"{name}-{token}-{i}",
                             pure=False) for i, args in enumerate(arguments)]
    index = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in as_completed(futures, loop=client.loop):
            finished(index[fut.key], fut.result())
            fut.release()
    except BaseException:
        client.cancel(futures)  # Ctrl-C or a failed call: stop what is queued
        raise
    return out
