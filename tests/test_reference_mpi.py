"""Serial and ``mpirun -n 2`` give the same tip displacement (up to solver tolerance)."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from reference_helpers import MPI_ENV, ROOT, SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, pytest.mark.mpi, pytest.mark.slow, needs_dolfinx]


def run_cli(prefix, *overrides):
    argv = [*prefix, sys.executable, "-m", "reference_fem", "run", os.path.join(SCENES, "cantilever.toml"),
            "--json", *[a for o in overrides for a in ("--set", o)]]
    done = subprocess.run(argv, cwd=ROOT, env=MPI_ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun is not installed")
def test_serial_and_two_ranks_agree():
    overrides = ("reference.divisions=[8,2,2]",)
    serial = run_cli([], *overrides)
    parallel = run_cli(["mpirun", "-n", "2", "--oversubscribe"], *overrides)
    assert serial["converged"] and parallel["converged"]
    assert parallel["provenance"]["machine"]["mpi_ranks"] == 2
    assert serial["dofs"] == parallel["dofs"]
    for a, b in zip(serial["tip_displacement"][:2], parallel["tip_displacement"][:2]):
        assert a == pytest.approx(b, rel=1e-7)
    assert -1.0 < serial["tip_displacement"][1] < -0.5
