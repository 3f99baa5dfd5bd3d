"""The dolfinx solid reference (SPEC section 7): nearly incompressible 3D solids on gmsh meshes.

Modules, in the order a run uses them: :mod:`.jit` (compile cache),
:mod:`.mesh` (gmsh box), :mod:`.materials` (UFL strain energies),
:mod:`.formulation` (element technologies, constraints), :mod:`.newton`,
:mod:`.scene_checks` and :mod:`.memory` (what is refused before meshing), :mod:`.statics`,
:mod:`.dynamics`, :mod:`.modal`, :mod:`.stress` (P, sigma, p at a point, SPEC 10),
:mod:`.probes`, :mod:`.sections` (section resultants), :mod:`.output` (JSON, provenance),
:mod:`.fields` (VTK), :mod:`.run` (``run_scene``), :mod:`.convergence`,
:mod:`.cli`.

Nothing from ``ancf`` is imported except ``scene`` (the shared scene
schema): a reference must not reuse what it verifies.
"""
import os

# One thread per MPI rank.  PETSc's MUMPS and BLAS would otherwise start an
# OpenMP/OpenBLAS pool per process that spins against the other ranks and the
# other jobs of a sweep (measured: a third of a run's time in the kernel on
# an idle 2-core machine, several times the run time on a busy one).  This
# takes effect only if set before numpy and petsc4py load, as in ``python -m
# reference_fem``; a user's own setting wins.
for _variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
