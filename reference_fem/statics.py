"""Statics: the dead loads (gravity, end load) ramped by load steps with adaptive increments (SPEC 7, 8).

Equilibrium at load factor ``lam`` is the stationary point of

    Pi(w; lam) = int_V W dV - lam int_V rho g . u dV

and the path ``lam = 0 -> 1`` is followed by Newton solves (:mod:`.newton`).
SPEC section 8 warns that the self-weight cantilever is far outside the
linear range already at 1 % of the load, so each increment

* starts from a *secant predictor* ``w = w_n + (dlam / dlam_prev)(w_n - w_{n-1})``
  through the two previous converged states (or ``w_n`` if that trial has
  ``J <= 0``),
* is *cut back* (halved, down to ``analysis.min_increment``) whenever Newton
  fails: no convergence, ``J <= 0`` or a non-finite residual, the state being
  restored to the last converged one,
* grows by 1.5 after an increment that converged in few iterations.

The first increment is ``1 / reference.load_steps``.  The step count is
capped by ``analysis.max_load_steps``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from scene.interruption import stopped_message

from .formulation import compile_form
from .newton import Newton

EASY_ITERATIONS = 6     # an increment that took at most this many grows the next one


@dataclass
class StaticResult:
    converged: bool
    message: str = ""
    load_factor: float = 0.0
    load_steps: int = 0
    rejected_steps: int = 0
    newton_iterations: int = 0
    history: list = field(default_factory=list)    # (lam, iterations) per accepted step
    stopped_by: int | None = None                   # the signal that interrupted the load stepping


class StaticSolver:
    """Load stepping for one :class:`Discretization` with conditions ``bcs``."""

    def __init__(self, disc, bcs, load, analysis: dict, load_steps: int):
        self.disc, self.analysis = disc, analysis
        self.load_steps = load_steps
        self.lam_c = fem.Constant(disc.mesh, PETSc.ScalarType(0.0))
        w = disc.w
        self.energy = disc.energy_density(w) * disc.dx - self.lam_c * disc.load_work(disc.split(w)[0], load)
        residual = ufl.derivative(self.energy, w, ufl.TestFunction(disc.W))
        self.newton = Newton(disc, residual, bcs, tolerance=analysis["tolerance"],
                             max_iterations=analysis["max_iterations"])
        # |f_ext| at full load: the force scale of the convergence test
        v = ufl.TestFunctions(disc.W)[0] if disc.mixed else ufl.TestFunction(disc.W)
        f = compile_form(disc.load_work(v, load))
        vec = fem_petsc.assemble_vector(f)
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fem_petsc.set_bc(vec, bcs, scale=0.0)
        self.f_full = float(np.sqrt(disc.mesh.comm.allreduce(
            float(np.sum(vec.array_r[self.newton.u_owned] ** 2)))))

    def solve(self, progress=None, long_run=None) -> StaticResult:
        """Follow ``lam = 0 -> 1``; ``progress``: a :func:`scene.progress.bar` over the load factor;
        ``long_run`` (:class:`scene.checkpoint.LongRun`): a signal stops the ranks together after
        the current increment (no checkpoint: the longest study run takes about two minutes)."""
        a = self.analysis
        w = self.disc.w.vector
        result = StaticResult(False)
        previous = w.copy()             # w_{n-1}
        current = w.copy()              # w_n
        lam, dlam, dlam_prev = 0.0, 1.0 / self.load_steps, None
        while lam < 1.0:
            if result.load_steps + result.rejected_steps >= a["max_load_steps"]:
                result.message = f"load stepping stopped after {a['max_load_steps']} increments at lam = {lam:.4g}"
                break
            dlam = min(dlam, 1.0 - lam)
            target = lam + dlam if 1.0 - (lam + dlam) > 1e-12 else 1.0
            self.lam_c.value = target
            # secant predictor through the two previous converged states
            current.copy(w)
            if dlam_prev is not None:
                w.axpy(dlam / dlam_prev, current - previous)
            w.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            if dlam_prev is not None and not self.newton.admissible():
                current.copy(w)
                w.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            outcome = self.newton.solve(target * self.f_full)
            result.newton_iterations += outcome.iterations
            if outcome.converged:
                current.copy(previous)
                w.copy(current)
                dlam_prev, lam = target - lam, target
                result.load_steps += 1
                result.history.append((lam, outcome.iterations))
                if progress:
                    progress.update_to(lam, steps=result.load_steps, newton=result.newton_iterations)
                if outcome.iterations <= EASY_ITERATIONS:
                    dlam = 1.5 * dlam_prev
                else:
                    dlam = dlam_prev
                if long_run is not None and lam < 1.0 and long_run.after_step(lam, lambda: None):
                    result.stopped_by = long_run.stopped_by
                    result.message = stopped_message(result.stopped_by, lam, dynamic=False)
                    break
                continue
            # cut back: restore the last converged state and halve the increment
            result.rejected_steps += 1
            current.copy(w)
            w.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            dlam /= 2
            result.message = outcome.message
            if dlam < a["min_increment"]:
                result.message = f"increment below analysis.min_increment at lam = {lam:.4g}: {outcome.message}"
                break
        result.load_factor = lam
        result.converged = lam >= 1.0 and result.stopped_by is None
        if result.converged:
            result.message = ""
        return result
