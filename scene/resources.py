"""Refusing a run the machine cannot hold, before anything is allocated.

Each solver estimates the memory a scene needs from its unknowns and its
quadrature (its own formula, in its own package) and asks :func:`check_memory`,
which compares the estimate with the memory the kernel says is available and
raises :class:`scene.SceneError` (exit 2) with both numbers when it does not fit.
"""
from __future__ import annotations

import os

from scene.definition import SceneError


def available_memory() -> int | None:
    """Bytes the kernel could give this process now (``MemAvailable``); None if unknown."""
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return None


def check_memory(estimate_bytes: float, key: str, what: str, fraction: float = 0.8) -> None:
    """SceneError naming ``key`` if ``estimate_bytes`` exceeds ``fraction`` of the available memory."""
    available = available_memory()
    if available is not None and estimate_bytes > fraction * available:
        raise SceneError(key, f"{what} needs an estimated {estimate_bytes / 2**30:.3g} GiB of memory; "
                              f"{available / 2**30:.3g} GiB are available (limit {fraction:.0%} of it)")
