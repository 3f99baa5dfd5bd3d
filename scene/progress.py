"""Progress of one long run on stderr (tqdm): load factor or simulated time, Newton iterations, ETA.

Both solvers report through :func:`bar`, which returns a null bar when
progress is off or tqdm is not installed (tqdm is an optional dependency of
the solvers), so solver code never tests whether anybody is watching.  The
bar appears only after ``delay`` seconds: short runs stay silent.  A dynamic run
also says once, after its first seconds, how many steps and how long it will
take when that is long, with or without a terminal (``forecast``).
"""
from __future__ import annotations

import sys
import time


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


class _Forecast:
    """A bar that also says once, on stderr, how long a long run will take (terminal or not).

    After ``after`` seconds of wall time (the first steps, the compilation behind them)
    the pace so far is extrapolated to ``total``; when that is more than ``long``
    seconds one line gives the steps and the time it predicts (each ``update_to`` is one
    accepted step)."""

    def __init__(self, shown, total: float, description: str, after: float = 10.0, long: float = 120.0):
        self.shown, self.total, self.description = shown, total, description
        self.after, self.long = after, long
        self.start, self.steps, self.said = time.monotonic(), 0, False

    def update_to(self, value: float, **postfix) -> None:
        self.steps += 1
        self.shown.update_to(value, **postfix)
        elapsed = time.monotonic() - self.start
        if self.said or elapsed < self.after or value <= 0.0:
            return
        self.said = True
        wall = elapsed * self.total / value
        if wall > self.long:
            print(f"{self.description}: at the pace of the first {elapsed:.0f} s (t = {value:.4g} s, "
                  f"{self.steps} steps) the run takes about {self.steps * self.total / value:.3g} steps and "
                  f"{_duration(wall)} to t = {self.total:g} s", file=sys.stderr, flush=True)

    def close(self) -> None:
        self.shown.close()


def _duration(seconds: float) -> str:
    for unit, size in (("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def bar(total: float, description: str, unit: str, enabled: bool, delay: float = 3.0, forecast: bool = False):
    """A progress bar with ``update_to(value, **postfix)`` and ``close()``; silent if not ``enabled``.

    ``forecast``: say once how long the run will take if that is long (:class:`_Forecast`),
    whether the bar is shown or not."""
    shown = _Silent()
    if enabled:
        try:
            shown = _Bar(total, description, unit, delay)
        except ImportError:
            pass
    return _Forecast(shown, total, description) if forecast else shown
