"""An interrupted JIT compile is harmless: the next run neither hangs nor breaks."""
import os
import signal
import subprocess
import sys
import time

import pytest

from reference_helpers import ROOT, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]

CHILD = """
import sys
import ufl
from mpi4py import MPI
from dolfinx import fem, mesh
from reference_fem.formulation import compile_form
from reference_fem.jit import compile_lock
domain = mesh.create_unit_cube(MPI.COMM_WORLD, 1, 1, 1, mesh.CellType.hexahedron)
V = fem.VectorFunctionSpace(domain, ("Q", 2))
u = fem.Function(V)
F = ufl.Identity(3) + ufl.grad(u)
J = ufl.det(F)
energy = (J ** (-2 / 3) * ufl.tr(F.T * F) - 3 + {c} * (J - 1) ** 2) * ufl.dx(metadata={{"quadrature_degree": 4}})
with compile_lock(MPI.COMM_WORLD):
    compile_form(ufl.derivative(ufl.derivative(energy, u), u))
print("compiled")
"""


def test_orphans_are_removed_under_the_lock(tmp_path):
    from mpi4py import MPI
    from reference_fem.jit import compile_lock
    (tmp_path / "libffcx_forms_dead.c").write_text("half")
    (tmp_path / "libffcx_forms_dead.o").write_text("half")
    (tmp_path / "libffcx_forms_good.c").write_text("done")
    (tmp_path / "libffcx_forms_good.c.cached").write_text("")
    with compile_lock(MPI.COMM_SELF, tmp_path):
        pass
    assert not (tmp_path / "libffcx_forms_dead.c").exists() and not (tmp_path / "libffcx_forms_dead.o").exists()
    assert (tmp_path / "libffcx_forms_good.c").exists()


def test_killed_compile_does_not_break_the_next_run(tmp_path):
    env = {**os.environ, "REFERENCE_FEM_CACHE": str(tmp_path)}
    code = CHILD.format(c=repr(1.0 + time.time() % 1))        # a form nobody compiled before
    child = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    caught = False
    while time.time() < deadline and child.poll() is None:
        orphans = [c for c in tmp_path.glob("libffcx_forms_*.c") if not c.with_suffix(".c.cached").exists()]
        if orphans:
            child.send_signal(signal.SIGKILL)
            caught = True
            break
        time.sleep(0.02)
    child.wait()
    if not caught:
        pytest.skip("the compile finished before it could be killed")
    assert any(not c.with_suffix(".c.cached").exists() for c in tmp_path.glob("libffcx_forms_*.c"))
    start = time.time()
    again = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                           text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "compiled" in again.stdout
    assert time.time() - start < 120            # no wait for the dead compile's timeout
    assert all(c.with_suffix(".c.cached").exists() for c in tmp_path.glob("libffcx_forms_*.c"))


QUIET_CHILD = """
import ufl
from mpi4py import MPI
from dolfinx import fem, mesh
from reference_fem.formulation import compile_form
from reference_fem.jit import compile_lock
domain = mesh.create_unit_cube(MPI.COMM_WORLD, 1, 1, 1, mesh.CellType.hexahedron)
u = fem.Function(fem.VectorFunctionSpace(domain, ("Q", 1)))
with compile_lock(MPI.COMM_WORLD):
    compile_form(ufl.inner(u, u) * {c} * ufl.dx)
print("compiled")
"""


def test_a_fresh_compile_prints_no_compiler_chatter(tmp_path):
    """FFCx's basicConfig and CFFI's INFO threshold on distutils' (root) log printed the gcc
    command lines of every first compile, also for a caller that never went through the CLI."""
    env = {**os.environ, "REFERENCE_FEM_CACHE": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", QUIET_CHILD.format(c=repr(2.0 + time.time() % 1))],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "compiled" in done.stdout
    assert list(tmp_path.glob("libffcx_forms_*.c.cached")), "nothing was compiled: the test tests nothing"
    assert "INFO" not in done.stderr and "gcc" not in done.stderr, done.stderr[:500]


def test_the_compile_filter_keeps_warnings_and_other_info():
    import logging
    from reference_fem.jit import QuietCompiler
    quiet = QuietCompiler()

    def record(level, path):
        return logging.LogRecord("root", level, path, 1, "message", None, None)
    assert not quiet.filter(record(logging.INFO, "/x/setuptools/_distutils/cmd.py"))
    assert quiet.filter(record(logging.WARNING, "/x/setuptools/_distutils/cmd.py"))
    assert quiet.filter(record(logging.INFO, "/x/studies/runner/worker.py"))


@pytest.mark.parametrize("threads", ["2"])
def test_a_compile_does_not_depend_on_the_blas_threads_of_its_process(tmp_path, threads):
    """The tabulated basis values FFCx writes into a form's C code go through LAPACK; a process
    with a multithreaded BLAS (numpy imported first, as under pytest) once wrote other digits
    into the shared cache than a study case's single-threaded one (reference_fem/jit.py)."""
    sources = []
    for n, blas in enumerate(("1", threads)):
        cache = tmp_path / f"cache{n}"
        env = {**os.environ, "REFERENCE_FEM_CACHE": str(cache), "OPENBLAS_NUM_THREADS": blas,
               "OMP_NUM_THREADS": blas}
        done = subprocess.run([sys.executable, "-c", "import numpy\n" + MIXED_CHILD], env=env, cwd=ROOT,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0 and "compiled" in done.stdout, done.stderr[-800:]
        sources.append({p.name: p.read_bytes() for p in cache.glob("libffcx_forms_*.c")})
    assert sources[0] and sources[0] == sources[1]


MIXED_CHILD = """
import ufl
from mpi4py import MPI
from reference_fem.formulation import Discretization, compile_form
from reference_fem.jit import compile_lock
from reference_fem.materials import Material
from reference_fem.mesh import box_mesh
with compile_lock(MPI.COMM_WORLD):
    disc = Discretization(box_mesh(1.0, 0.1, 0.1, (4, 1, 1)), "q2-q1", Material("neo-hookean", 1e9, 1000.0, {(1, 0): 1e6}), 4)
    energy = disc.energy_density(disc.w) * disc.dx
    compile_form(ufl.derivative(ufl.derivative(energy, disc.w), disc.w))
print("compiled")
"""
