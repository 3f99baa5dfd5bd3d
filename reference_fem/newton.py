"""Newton's method for the discrete equilibrium equations, with MUMPS.

Solves ``R(w) = 0`` for a residual form ``R = dPi/dw`` (or its dynamic
counterpart) with the exact tangent ``K = dR/dw``:

    K(w_i) dw = R(w_i),   w_{i+1} = w_i - alpha dw,

each linear system by a direct LU factorisation (MUMPS through PETSc's KSP;
``preonly`` + ``cholesky``, i.e. LDL^T, as the tangents are symmetric).  Dirichlet conditions enter as in dolfinx's
``NonlinearProblem``: lifting and ``set_bc`` make the correction hit the
prescribed values exactly.

*Admissibility (SPEC section 2).*  A trial state with ``J <= 0`` at any
quadrature point, or a residual that is not finite, is not a state: the step
length ``alpha`` is halved until the trial is admissible; if that fails the
solve reports failure and the caller (load stepping, time stepping) cuts its
increment back.  ``J^(-2/3)`` of a negative ``J`` is never used for anything.
A solve also counts as converged when the displacement correction falls below
``STEP_TOLERANCE`` times the displacement while the force residual is within
``sqrt(tolerance)`` (the roundoff floor of a stiff penalty under a small
load).  A solve whose force residual is still above its starting value after
``DIVERGED_AFTER`` iterations is given up early: a smaller increment is
cheaper than the remaining iterations.

*Why no energy line search.*  SPEC section 8 suggests one.  It was tried
(backtracking on the reduced potential ``Pi_h(u)`` with the pressure
eliminated exactly, ``p*(u) = k M_p^-1 int (J - 1) q dV``): on the
self-weight cantilever with Q2/Q1 it needed 2.3x (without resetting ``p``)
to >4x (with ``p = p*(u)`` after each step) the Newton iterations of the
plain full step, because the tangent is indefinite on the way and the
Newton direction is then no descent direction.  The mixed form's linear
pressure already removes the stiff volumetric overshoot SPEC 8 describes;
the remaining robustness comes from the predictor and the cut-back of
:mod:`.statics`.

*Convergence.*  The residual has a force block (N) and, for mixed elements, a
pressure block ``int (theta - p/k) q dV`` (m^3); their norms are not
comparable, so each block is tested against its own scale: forces against
``max(|f_ext|, |R_u(w_0)|)`` and the pressure block against ``|int q dV|``
(so its test is on the volumetric strain), both with the relative tolerance
``analysis.tolerance``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from .formulation import compile_form

DIVERGED_AFTER = 10
STEP_TOLERANCE = 1e-10     # |du| / |u| below which a stalled residual counts as converged


@dataclass
class NewtonResult:
    converged: bool
    iterations: int
    message: str = ""


def _block_norm(vec, dofs, comm):
    return float(np.sqrt(comm.allreduce(float(np.sum(vec.array_r[dofs] ** 2)))))


class Newton:
    """Newton's method on one residual form of a :class:`Discretization` state."""

    def __init__(self, disc, residual, bcs, *, tolerance=1e-8, max_iterations=25,
                 max_halvings=10, prefix="reference_fem_"):
        self.disc, self.bcs = disc, bcs
        self.tolerance, self.max_iterations, self.max_halvings = tolerance, max_iterations, max_halvings
        w = disc.w
        self.R_form = compile_form(residual)
        self.K_form = compile_form(ufl.derivative(residual, w, ufl.TrialFunction(disc.W)))
        J = ufl.det(disc.deformation_gradient(w))
        self.bad_volume = compile_form(ufl.conditional(ufl.le(J, 0.0), 1.0, 0.0) * disc.dx)
        self.K = fem_petsc.create_matrix(self.K_form)
        self.K.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        self.R = fem_petsc.create_vector(self.R_form)
        self.dw = self.R.duplicate()
        comm = disc.mesh.comm
        size_local = disc.W.dofmap.index_map.size_local * disc.W.dofmap.index_map_bs
        self.u_owned = disc.u_dofs[disc.u_dofs < size_local]
        self.p_owned = disc.p_dofs[disc.p_dofs < size_local]
        if disc.mixed:
            _, q = ufl.TestFunctions(disc.W)
            ones = fem_petsc.assemble_vector(compile_form(q * disc.dx))
            ones.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            self.p_scale = _block_norm(ones, self.p_owned, comm)
        else:
            self.p_scale = 1.0
        self.ksp = PETSc.KSP().create(comm)
        self.ksp.setOptionsPrefix(prefix)
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("cholesky")             # LDL^T: the tangents are symmetric (indefinite if mixed)
        pc.setFactorSolverType("mumps")
        opts = PETSc.Options()
        opts[prefix + "mat_mumps_icntl_14"] = 200   # workspace head-room for the indefinite mixed systems
        self.ksp.setFromOptions()
        self.comm = comm
        self.verbose = False

    # -- pieces -------------------------------------------------------------
    def admissible(self) -> bool:
        """``J > 0`` at every quadrature point of the current state."""
        bad = self.comm.allreduce(fem.assemble_scalar(self.bad_volume))
        return bad == 0.0

    def assemble_residual(self):
        w = self.disc.w
        with self.R.localForm() as loc:
            loc.set(0.0)
        fem_petsc.assemble_vector(self.R, self.R_form)
        fem_petsc.apply_lifting(self.R, [self.K_form], bcs=[self.bcs], x0=[w.vector], scale=-1.0)
        self.R.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        fem_petsc.set_bc(self.R, self.bcs, w.vector, -1.0)
        return self.R

    def residual_norms(self):
        return (_block_norm(self.R, self.u_owned, self.comm), _block_norm(self.R, self.p_owned, self.comm))

    def _update(self, alpha):
        w = self.disc.w
        w.vector.axpy(-alpha, self.dw)
        w.vector.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)

    def _line_search(self) -> str:
        """Take ``w - alpha dw`` with the largest ``alpha = 2^-m`` that is admissible."""
        alpha = 1.0
        self._update(alpha)
        for _ in range(self.max_halvings):
            if self.admissible():
                return ""
            self._update(-alpha / 2)      # back to w_i - alpha/2 dw
            alpha /= 2
        return "J <= 0: no admissible Newton step"

    # -- the iteration ------------------------------------------------------
    def solve(self, force_scale: float) -> NewtonResult:
        """Iterate from the current state ``disc.w``; on failure ``disc.w`` is garbage
        (the caller restores its last good state)."""
        if not self.admissible():
            return NewtonResult(False, 0, "J <= 0 at a quadrature point of the predictor")
        scale_u = None
        for it in range(self.max_iterations + 1):
            self.assemble_residual()
            r_u, r_p = self.residual_norms()
            if not (np.isfinite(r_u) and np.isfinite(r_p)):
                return NewtonResult(False, it, "residual is not finite")
            if scale_u is None:
                r_first, scale_u = r_u, max(force_scale, r_u, 1e-300)
            if self.verbose:
                print(f"  newton {it}: |R_u|/scale = {r_u / scale_u:.3e}  |R_p|/scale = {r_p / self.p_scale:.3e}", flush=True)
            if r_u <= self.tolerance * scale_u and r_p <= self.tolerance * self.p_scale:
                return NewtonResult(True, it)
            if it == self.max_iterations:
                return NewtonResult(False, it, f"no convergence in {it} Newton iterations "
                                               f"(|R_u|/scale = {r_u / scale_u:.2e})")
            self.K.zeroEntries()
            fem_petsc.assemble_matrix(self.K, self.K_form, bcs=self.bcs)
            self.K.assemble()
            self.ksp.setOperators(self.K)
            self.ksp.solve(self.R, self.dw)
            if self.ksp.getConvergedReason() < 0 or not np.isfinite(self.dw.norm()):
                return NewtonResult(False, it, "the linear solve failed (singular tangent?)")
            if it >= DIVERGED_AFTER and r_u > r_first:
                return NewtonResult(False, it, f"Newton diverges (|R_u| above its start after {it} iterations)")
            message = self._line_search()
            if message:
                return NewtonResult(False, it + 1, message)
            # roundoff floor: with k/mu ~ 1e3 and a small load the residual may stall
            # near 1e-8 |f_ext| although the state no longer changes
            step = _block_norm(self.dw, self.u_owned, self.comm)
            size = _block_norm(self.disc.w.vector, self.u_owned, self.comm)
            if step <= STEP_TOLERANCE * size and r_u <= np.sqrt(self.tolerance) * scale_u:
                return NewtonResult(True, it + 1)
        return NewtonResult(False, self.max_iterations, "unreachable")
