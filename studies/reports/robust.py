"""Robust picks: a configuration is within a tolerance only if its model stays within it when refined.

A stored ANCF run can be within a tolerance of the converged solid by
cancellation: at one resolution the discretization error happens to offset
the model's own error, and the next resolution is farther off (the warping
section with sri at 48 elements: 0.03 % on the Table-1 tip, about 0.28 % when
refined).  A user who takes such a pick to a beam of their own gets the
model's error, not the lucky one.  So the recommendations count a run P of
model M (element, treatment, layers, ties, quadrature; in dynamics also the
integrator and its step control) at n elements as within a tolerance T only
when

    e(P) <= T  and  e(Q) <= T for every stored run Q of M with more elements than n,
    and there is at least one such Q,

and they quote its *model error from n elements on*,

    e_M(P) = max(e(P), max over those Q of e(Q)),

which is never closer than the finer runs by cancellation.  A run without a
finer one is *unconfirmed*: the owning study declares that refinement (the
``*-refined`` sweeps, docs/studies.md "Robust picks") and the next
regeneration decides.  Solid runs are not subject to the rule: each is a level
of a sequence converging to the reference itself.
"""
from __future__ import annotations

from dataclasses import dataclass

from studies.reports.quantities import Point

TOLERANCES = (0.01, 0.05)   # fractions of a quantity's scale: the recommendations' two


def finer_runs(point: Point, points) -> list[Point]:
    """The stored runs of ``point``'s model with more elements, coarse to fine."""
    return sorted((p for p in points if not p.solid and p.model == point.model and p.elements > point.elements),
                  key=lambda p: p.elements)


def model_error(point: Point, points) -> float:
    """e_M: the largest error of the model from ``point``'s resolution on (module docstring)."""
    return max([point.error] + [p.error for p in finer_runs(point, points)])


def holds(point: Point, points, tolerance: float) -> bool:
    """Whether ``point`` is within ``tolerance`` by the rule: itself and every finer run of its model."""
    return bool(finer_runs(point, points)) and model_error(point, points) <= tolerance


def why_not(point: Point, points, tolerance: float) -> str:
    """Why a run within ``tolerance`` does not count: unconfirmed, or which finer run leaves it."""
    finer = finer_runs(point, points)
    if not finer:
        return "no finer run of its model stored"
    worst = max(finer, key=lambda p: p.error)
    return f"{100 * worst.error:.3g} % at {worst.elements} el."


@dataclass(frozen=True)
class Pick:
    """The cheapest robust run of a tolerance, with what it beat by the rule alone."""

    point: Point
    error: float               # e_M, the model error from the pick's resolution on
    confirmed_to: int          # the finest stored resolution of its model (elements)


def pick_of(point: Point, points) -> Pick:
    """``point`` as a pick: with its model's error from its resolution on and the finest stored one
    (it needs a finer run)."""
    return Pick(point, model_error(point, points), finer_runs(point, points)[-1].elements)


def cheapest_robust(points, tolerance: float) -> Pick | None:
    """The ANCF run of the shortest wall time that holds ``tolerance`` (None if none does)."""
    timed = [p for p in points if not p.solid and p.time is not None]
    holding = [p for p in timed if p.error <= tolerance and holds(p, timed, tolerance)]
    best = min(holding, key=lambda p: (p.time, p.error), default=None)
    return None if best is None else pick_of(best, timed)


def removed(points, tolerance: float) -> list[tuple[Point, str]]:
    """The runs cheaper than the robust pick (all, where there is none) that are within ``tolerance``
    by their own error but not by the rule, each with the reason, cheapest first."""
    timed = [p for p in points if not p.solid and p.time is not None]
    pick = cheapest_robust(points, tolerance)
    limit = pick.point.time if pick else float("inf")
    out = [(p, why_not(p, timed, tolerance)) for p in sorted(timed, key=lambda p: (p.time, p.error))
           if p.error <= tolerance and p.time < limit and not holds(p, timed, tolerance)]
    return out
