"""Independent PyBullet trials spread over a process pool.

Every trial is a plain picklable task (a module-level function and its arguments, scenes
passed as their ``SceneConfig``), so its result depends on the task alone: the answers come
back in the tasks' order and are the same for any number of workers. Workers are spawned,
not forked, so a progress thread in the parent cannot deadlock them.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

from sim.errors import SimError, SimInputError
from sim.report import Progress, no_progress

logger = logging.getLogger(__name__)


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def check_workers(workers: int | None) -> int:
    """``workers`` as a count; None means :func:`default_workers`.

    Raises:
        SimInputError: if it is not an integer >= 1.
    """
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise SimInputError.for_field("workers", workers, "an integer >= 1")
    return workers


def run_tasks(
    function: Callable,
    tasks: Sequence[tuple],
    *,
    workers: int | None = None,
    progress: Progress = no_progress,
    label: str = "trials",
    fresh_processes: bool = False,
) -> list:
    """``[function(*task) for task in tasks]``, over ``workers`` processes.

    Args:
        function: A module-level function (picklable).
        tasks: Its argument tuples.
        workers: Processes; None uses every core; 1 runs here, in this process (unless
            ``fresh_processes``).
        progress: Called with (done, total, label) as results arrive.
        label: What the progress line says.
        fresh_processes: Run every task in a process of its own, even with one worker: for
            tasks whose libraries keep state per process (OMPL takes its seed once).

    Raises:
        SimError: a task's error, re-raised with which task it was.
    """
    workers = min(check_workers(workers), max(1, len(tasks)))
    total = len(tasks)
    results: list = [None] * total
    if workers == 1 and not fresh_processes:
        for index, task in enumerate(tasks):
            results[index] = function(*task)
            progress(index + 1, total, label)
        return results
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                             max_tasks_per_child=1 if fresh_processes else None) as pool:
        futures = {pool.submit(function, *task): index for index, task in enumerate(tasks)}
        done = 0
        for future in as_completed(futures):
            index = futures[future]
            try:
                results[index] = future.result()
            except BaseException as error:
                pool.shutdown(wait=False, cancel_futures=True)
                if isinstance(error, SimError) or not isinstance(error, Exception):
                    raise
                # a worker's failure, named by its task
                raise SimError(f"{label}: task {index} failed: {error}") from error
            done += 1
            progress(done, total, label)
    return results
