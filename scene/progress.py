"""Progress of one long run on stderr (tqdm): load factor or simulated time, Newton iterations, ETA.

Both solvers report through :func:`bar`, which returns a null bar when
progress is off or tqdm is not installed (tqdm is an optional dependency of
the solvers), so solver code never tests whether anybody is watching.  The
bar appears only after ``delay`` seconds: short runs stay silent.
"""
from __future__ import annotations

import sys


class _Silent:
    def update_to(self, value: float, **postfix) -> None:
        pass

    def close(self) -> None:
        pass


class _Bar:
    def __init__(self, total: float, description: str, unit: str, delay: float):
        from tqdm import tqdm
        self._bar = tqdm(total=total, desc=description, unit=unit, file=sys.stderr, delay=delay,
                         dynamic_ncols=True, leave=False,
                         bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} {unit} "
                                    "[{elapsed}<{remaining}{postfix}]")

    def update_to(self, value: float, **postfix) -> None:
        """Move the bar to ``value`` (of ``total``); ``postfix`` are shown beside it (e.g. newton=12)."""
        if postfix:
            self._bar.set_postfix(postfix, refresh=False)
        # update(), not refresh(): it honours ``delay`` (short runs stay silent) and ``mininterval``
        self._bar.update(min(value, self._bar.total) - self._bar.n)

    def close(self) -> None:
        self._bar.close()


def bar(total: float, description: str, unit: str, enabled: bool, delay: float = 3.0):
    """A progress bar with ``update_to(value, **postfix)`` and ``close()``; silent if not ``enabled``."""
    if not enabled:
        return _Silent()
    try:
        return _Bar(total, description, unit, delay)
    except ImportError:
        return _Silent()
