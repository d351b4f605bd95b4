"""A campaign task that kills its worker process once, to test that Dask retries it."""

import os
from pathlib import Path

from uavmilp.campaigns import plan_row


def kill_once_then_plan(task, *, marker, victim):
    """Runs `plan_row`, except that the first time it sees member `victim` it creates
    `marker` and ends its worker process at once (as a crash or an OOM kill would)."""
    if task["scenario_id"] == victim:
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.write(fd, str(os.getpid()).encode())
            os.close(fd)
            os._exit(17)
    return plan_row(task)


def count_runs(task, *, log_dir):
    """Runs `plan_row` and leaves one file per run, to count how often each member ran."""
    Path(log_dir, f"{task['scenario_id']}-{os.getpid()}-{os.urandom(4).hex()}").touch()
    return plan_row(task)


def kill_always(task, *, victim):
    """Ends its worker process every time it runs member `victim` (a poison task)."""
    if task["scenario_id"] == victim:
        os._exit(17)
    return plan_row(task)
