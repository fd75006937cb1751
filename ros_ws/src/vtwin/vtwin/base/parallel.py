"""``[fn(x) for x in items]`` in forked worker processes, results in order.

The physics core's only parallelism: the diagnosis evaluates the hypotheses of a round side by side,
and :func:`vtwin.diagnosis.locate.locate` compares trials side by side.  Workers are forked, so they inherit
the caller's state (databases, radiation fits, replays so far) without pickling it; only each
result travels back.  Each item is computed exactly as in the serial loop, so the results are the
same (``tests/test_diagnose_independent.py`` compares a whole diagnosis run both ways).

Serial (in this process) when ``jobs`` is 1, when there is one item, where ``fork`` is not
available, and inside a worker (no nested pools).
"""

from __future__ import annotations

import multiprocessing as mp
import os

_TASK = None  # (function, items) the forked workers call
_IN_WORKER = False


def _mark_worker():
    global _IN_WORKER
    _IN_WORKER = True


def _call(i: int):
    fn, items = _TASK
    return fn(items[i])


def resolve_jobs(jobs: int, n_items: int) -> int:
    """Worker count: ``jobs`` (0: one per core), at most one per item; 1 inside a worker."""
    if jobs < 0:
        raise ValueError(f"jobs must be 0 (one per core) or more, got {jobs}")
    j = (os.cpu_count() or 1) if jobs == 0 else int(jobs)
    if _IN_WORKER or "fork" not in mp.get_all_start_methods():
        return 1
    return max(1, min(j, n_items))


def fork_map(fn, items, jobs: int = 0, *, first=None) -> list:
    """``[fn(x) for x in items]`` with ``jobs`` forked workers (0: one per core).

    ``first``: indices of the items to hand out first (the longest, so that the workers finish
    together); the results are in the order of ``items`` whatever it is."""
    global _TASK
    items = list(items)
    n = len(items)
    j = resolve_jobs(jobs, n)
    if j <= 1:
        return [fn(x) for x in items]
    order = list(first or [])
    order += [i for i in range(n) if i not in set(order)]
    _TASK = (fn, items)
    try:
        with mp.get_context("fork").Pool(j, initializer=_mark_worker) as pool:
            res = pool.map(_call, order, chunksize=1)
    finally:
        _TASK = None
    out = [None] * n
    for i, r in zip(order, res):
        out[i] = r
    return out
