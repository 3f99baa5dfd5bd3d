"""Where a result came from: git state, library versions, machine, date.

The git state is taken once per sweep by the master; versions and machine
are taken by each case's own process after the solve, so a case run on
another MPI node says which node and which libraries it used.  Nothing here
imports a heavy library: a version is read from the module if the solver
imported it (and listed under ``imported``), otherwise from the installed
package's metadata.
"""
from __future__ import annotations

import datetime
import importlib.metadata
import os
import platform
import socket
import subprocess
import sys
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent

# module -> distribution name whose metadata has its version
_LIBRARIES = {"numpy": "numpy", "scipy": "scipy", "dolfinx": "fenics-dolfinx", "basix": "fenics-basix",
              "ufl": "fenics-ufl", "petsc4py": "petsc4py", "gmsh": "gmsh", "mpi4py": "mpi4py"}


def now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).astimezone().isoformat(timespec="seconds")


def git_state(repository: Path = REPOSITORY) -> dict:
    """``{"commit", "dirty"}`` of the working tree (``None`` values outside git)."""
    def git(*args):
        return subprocess.run(["git", "-C", str(repository), *args], capture_output=True,
                              text=True, timeout=30, check=True).stdout.strip()
    try:
        return {"commit": git("rev-parse", "HEAD"),
                "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))}
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}


def library_versions() -> dict:
    """Python and the numerical libraries; ``imported`` lists those this process loaded."""
    versions, imported = {"python": platform.python_version()}, []
    for module_name, distribution in _LIBRARIES.items():
        module = sys.modules.get(module_name)
        if module is not None:
            imported.append(module_name)
        version = getattr(module, "__version__", None)
        if version is None:
            try:
                version = importlib.metadata.version(distribution)
            except importlib.metadata.PackageNotFoundError:
                continue
        versions[module_name] = version
    petsc = sys.modules.get("petsc4py.PETSc")   # the PETSc library itself, if it was loaded
    if petsc is not None:
        versions["petsc"] = ".".join(map(str, petsc.Sys.getVersion()))
    versions["imported"] = imported
    return versions


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"hostname": socket.gethostname(), "cpu": cpu, "cores": os.cpu_count(),
            "system": f"{platform.system()} {platform.release()}"}
