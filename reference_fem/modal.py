"""Small vibrations of the solid about its unloaded reference (SPEC section 9).

The discrete problem
--------------------
Linearized about the straight, unloaded reference ``w = (u, p) = 0``, the
equations of motion of the mixed solid (:mod:`reference_fem.formulation`,
SPEC section 7) are the generalized eigenproblem

    K0 phi = lambda M phi,      lambda = omega^2,   f = omega / (2 pi),

with ``K0`` the Jacobian of the residual ``R = dPi/dw`` at ``w = 0`` (the
same UFL energy, element and quadrature as the statics, so the same
discretization) and ``M`` the kinetic energy's mass

    M = int_V rho du . dv dV          (no entry for the pressure).

For a mixed element ``K0`` is the symmetric, indefinite saddle-point matrix

    [ K_uu   B^T        ]      [ M_uu  0 ]
    [ B     -M_p / k    ],     [ 0     0 ],

and the pressure block has no mass.  Instead of condensing ``p`` out we
solve the pencil as it is: the pressure unknowns are eigenvectors of
*infinite* eigenvalue, and so are the supported displacements when ``K0`` is
assembled with a 1 and ``M`` with a 0 on their diagonals (their rows and
columns otherwise zero).  Every finite eigenvalue is then one of the
constrained, condensed problem, and there are as many as free displacement
unknowns.

Shift and invert
----------------
SLEPc's Krylov-Schur iterates with ``(K0 - sigma M)^-1 M`` (spectral
transform ``sinvert``), whose eigenvalues ``nu = 1 / (lambda - sigma)`` are
largest for the ``lambda`` nearest the shift; the infinite ones become
``nu = 0`` and never come out.  The indefinite ``K0 - sigma M`` is factorized
once by MUMPS (``LDL^T``).  The shift is slightly *negative*,

    sigma = -G b^2 / (rho L^4),     b = min(h, w),

about a third of the lowest bending eigenvalue of the clamped beam, so that
``K0 - sigma M`` stays regular when the supports leave rigid motions free (a
line pin leaves the rotation about it, no support leaves six) and the
lowest eigenvalues, rigid ones included, come out first.  Nothing but the
iteration count depends on it.

Naming a mode
-------------
Each mode is normalized to ``phi^T M phi = 1`` and evaluated at the material
points of :func:`scene.modes.sample_points`, by which
:func:`scene.modes.classify` names it for both solvers alike.  Equal
frequencies (the two bending families of a square section) make any
combination of their modes a mode: within a cluster of eigenvalues equal to
``CLUSTER`` the basis is rotated (orthogonally, so it stays M-orthonormal)
to the eigenvectors of ``sum_i (i + 1) U_i^T U_i``, ``U_i`` the samples'
``i``-th displacement components, which separates the in-plane family (``u_y``
at the samples) from the out-of-plane one (no ``u_y`` at any sample, by the
section's symmetry); the sign of each mode makes its largest sample
component positive.  So serial and parallel runs report the same shapes.
A negative eigenvalue (roundoff of a rigid mode) is reported as the negative
frequency ``-sqrt(-lambda) / (2 pi)``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc
from petsc4py import PETSc

from scene import SceneError
from scene.modes import classify, sample_points, shares

from .formulation import compile_form
from .probes import PointSet

TOLERANCE = 1e-10       # SLEPc's relative residual tolerance of an eigenpair
MAX_ITERATIONS = 500    # Krylov-Schur restarts
CLUSTER = 1e-7          # relative gap of eigenvalues treated as one (degenerate) eigenvalue
PREFIX = "reference_fem_modal_"


@dataclass
class Mode:
    eigenvalue: float          # lambda = omega^2, 1/s^2
    frequency_hz: float
    samples: np.ndarray        # (n, 3) displacement at scene.modes.sample_points, M-normalized
    name: str = ""
    shares: dict = field(default_factory=dict)


@dataclass
class ModalResult:
    converged: bool
    modes: list
    message: str = ""
    iterations: int = 0
    converged_pairs: int = 0
    shift: float = 0.0
    vectors: list = field(default_factory=list)    # PETSc Vecs on disc.W, M-normalized, as the modes
    free_unknowns: int = 0

    def fields(self) -> dict:
        """The result fields of a modal run (docs/reference_fem.md): frequencies, named modes, statistics."""
        return {"converged": self.converged, "message": self.message,
                "frequencies_hz": [m.frequency_hz for m in self.modes],
                "modes": [{"frequency_hz": m.frequency_hz, "class": m.name, "shares": m.shares,
                           "samples": m.samples.tolist()} for m in self.modes],
                "statistics": {"eigensolver": "SLEPc Krylov-Schur, shift-and-invert (MUMPS)",
                               "iterations": self.iterations, "converged_pairs": self.converged_pairs,
                               "shift": self.shift, "free_unknowns": self.free_unknowns}}


def free_displacements(disc, bcs) -> int:
    """The displacement unknowns the supports leave free: the count of finite eigenvalues."""
    ones = fem.Function(disc.W)
    ones.x.array[:] = 1.0
    fem_petsc.set_bc(ones.vector, bcs, scale=0.0)        # the supported values become 0 (g - x0 = -1 + 1)
    size_local = disc.W.dofmap.index_map.size_local * disc.W.dofmap.index_map_bs
    owned = disc.u_dofs[disc.u_dofs < size_local]
    return int(disc.mesh.comm.allreduce(int(np.count_nonzero(ones.x.array[owned] != 0.0))))


def frequency(eigenvalue: float) -> float:
    """``f = sqrt(lambda) / (2 pi)``, negative for a (roundoff-)negative ``lambda``."""
    return float(np.sign(eigenvalue) * np.sqrt(abs(eigenvalue)) / (2.0 * np.pi))


class ModalAnalysis:
    """The lowest ``modes`` eigenpairs of one :class:`Discretization` with supports ``bcs``."""

    def __init__(self, disc, bcs, modes: int):
        self.disc, self.bcs, self.modes = disc, bcs, int(modes)
        self.free = free = free_displacements(disc, bcs)
        if self.modes > free:
            raise SceneError("analysis.modes", f"{self.modes} modes asked, but the supported mesh has only "
                                               f"{free} free displacement unknowns; ask fewer or refine")
        disc.w.x.array[:] = 0.0                              # the unloaded reference
        w, W = disc.w, disc.W
        du, v = ufl.TrialFunction(W), ufl.TestFunction(W)
        residual = ufl.derivative(disc.energy_density(w) * disc.dx, w, v)
        self.K_form = compile_form(ufl.derivative(residual, w, du))
        (u_trial, _), (u_test, _) = disc.split(du), disc.split(v)
        self.M_form = compile_form(disc.material.density * ufl.inner(u_trial, u_test) * disc.dx)
        beam, material = disc.beam_mesh, disc.material
        b = min(beam.height, beam.width)
        self.shift = -material.shear_modulus * b**2 / (material.density * beam.length**4)
        self.points = PointSet(disc, sample_points(beam.length, beam.height, beam.width), key="analysis.modes")

    def _assemble(self):
        K = fem_petsc.assemble_matrix(self.K_form, bcs=self.bcs, diagonal=1.0)
        K.assemble()
        M = fem_petsc.assemble_matrix(self.M_form, bcs=self.bcs, diagonal=0.0)
        M.assemble()
        for A in (K, M):
            A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        return K, M

    def _eigensolver(self, K, M):
        from slepc4py import SLEPc
        eps = SLEPc.EPS().create(self.disc.mesh.comm)
        eps.setOptionsPrefix(PREFIX)
        eps.setOperators(K, M)
        eps.setProblemType(SLEPc.EPS.ProblemType.GHEP)
        eps.setType(SLEPc.EPS.Type.KRYLOVSCHUR)
        eps.setDimensions(nev=self.modes)
        eps.setTolerances(TOLERANCE, MAX_ITERATIONS)
        eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
        eps.setTarget(self.shift)
        st = eps.getST()
        st.setType(SLEPc.ST.Type.SINVERT)
        st.setShift(self.shift)
        ksp = st.getKSP()
        ksp.setType("preonly")
        pc = ksp.getPC()
        pc.setType("cholesky")                               # LDL^T of the indefinite K0 - sigma M
        pc.setFactorSolverType("mumps")
        PETSc.Options()[PREFIX + "st_mat_mumps_icntl_14"] = 200
        eps.setFromOptions()
        return eps

    def _samples(self, vector) -> np.ndarray:
        function = fem.Function(self.disc.W)
        vector.copy(function.vector)
        function.x.scatter_forward()
        u = function.sub(0).collapse() if self.disc.mixed else function
        return self.points.displacement(u)

    def solve(self) -> ModalResult:
        K, M = self._assemble()
        self.matrices = (K, M)
        eps = self._eigensolver(K, M)
        eps.solve()
        found = eps.getConverged()
        result = ModalResult(False, [], iterations=eps.getIterationNumber(), converged_pairs=found,
                             shift=self.shift, free_unknowns=self.free)
        if found < self.modes:
            result.message = (f"SLEPc converged {found} of {self.modes} eigenpairs in "
                              f"{result.iterations} iterations ({eps.getConvergedReason()})")
            return result
        pairs = []
        Mx = K.createVecRight()
        for i in range(found):
            x = K.createVecRight()
            lam = eps.getEigenpair(i, x).real
            M.mult(x, Mx)
            x.scale(1.0 / np.sqrt(x.dot(Mx)))
            pairs.append((lam, x))
        pairs.sort(key=lambda pair: pair[0])
        pairs = pairs[:self.modes]
        eigenvalues = [lam for lam, _ in pairs]
        vectors = [x for _, x in pairs]
        samples = [self._samples(x) for x in vectors]
        vectors, samples = self._separate_clusters(eigenvalues, vectors, samples)
        beam = self.disc.beam_mesh
        for lam, x, s in zip(eigenvalues, vectors, samples):
            sign = 1.0 if s.flat[np.argmax(np.abs(s))] >= 0.0 else -1.0
            x.scale(sign)
            f = frequency(lam)
            result.modes.append(Mode(lam, f, sign * s, classify(s, beam.height, beam.width, f),
                                     shares(s, beam.height, beam.width)))
            result.vectors.append(x)
        result.converged = True
        return result

    @staticmethod
    def _separate_clusters(eigenvalues, vectors, samples):
        """Rotate each cluster of equal eigenvalues to modes of separate classes (module docstring)."""
        vectors, samples = list(vectors), list(samples)
        start = 0
        while start < len(eigenvalues):
            end = start + 1
            while end < len(eigenvalues) and abs(eigenvalues[end] - eigenvalues[start]) <= CLUSTER * max(
                    abs(eigenvalues[start]), abs(eigenvalues[end]), 1e-300):
                end += 1
            if end - start > 1:
                U = np.stack([samples[i] for i in range(start, end)], axis=-1)    # (points, 3, m)
                weighted = sum((c + 1) * U[:, c, :].T @ U[:, c, :] for c in range(3))
                _, R = np.linalg.eigh(weighted)
                old = vectors[start:end]
                for j in range(end - start):
                    x = old[0].duplicate()
                    x.set(0.0)
                    for i, y in enumerate(old):
                        x.axpy(R[i, j], y)
                    vectors[start + j] = x
                    samples[start + j] = np.tensordot(U, R[:, j], axes=([2], [0]))
            start = end
        return vectors, samples
