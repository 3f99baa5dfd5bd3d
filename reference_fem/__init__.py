"""The dolfinx solid reference (SPEC section 7): nearly incompressible 3D solids on gmsh meshes.

Modules, in the order a run uses them: :mod:`.jit` (compile cache),
:mod:`.mesh` (gmsh box), :mod:`.materials` (UFL strain energies),
:mod:`.formulation` (element technologies, constraints), :mod:`.newton`,
:mod:`.statics`, :mod:`.dynamics`, :mod:`.probes`, :mod:`.output`,
:mod:`.run` (``run_scene``), :mod:`.convergence`, :mod:`.cli`.

Nothing from ``ancf`` is imported except ``ancf.scene`` (the shared scene
schema): a reference must not reuse what it verifies.
"""
