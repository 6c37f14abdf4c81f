"""The machine a study ran on, as its summaries and run records keep it."""

from __future__ import annotations

import os
import pathlib
import platform


def _cpu_model() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine(torch_threads: int | None = None) -> dict:
    """The machine at this moment: platform, Python, CPU model, the cores this process may use (and the machine's),
    torch's intra-op threads and the 1/5/15-minute load averages.

    :param torch_threads: the threads the measured work ran with, when a child process did it (a training run's
        ``--num-threads``); by default this process's own
    """
    import torch as th

    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": _cpu_model(),
        "cores": usable,
        "machine_cores": os.cpu_count(),
        "torch_threads": th.get_num_threads() if torch_threads is None else int(torch_threads),
        "load_average": [round(load, 2) for load in os.getloadavg()],
    }


def describe_machine(record: dict | str) -> str:
    """The machine line of a page: :func:`machine`'s record (a summary written before it kept a sentence)."""
    if isinstance(record, str):
        return record
    load = ", ".join(f"{value:.2f}" for value in record["load_average"])
    return (
        f"{record['platform']}, Python {record['python']}, {record['cpu']}, {record['cores']} of "
        f"{record['machine_cores']} cores, {record['torch_threads']} torch threads, load average {load} (1, 5, 15 min)"
    )
