"""Just-in-time compilation: one project-local cache, safe against killed compiles.

dolfinx compiles every form, element and expression with FFCx + CFFI into a
cache folder.  Two things matter for a verification tool:

* The cache lives inside the project (``<repo>/.cache/fenics``, ignored by
  git), never in the home folder.  ``REFERENCE_FEM_CACHE`` overrides it.
  Importing this module makes it dolfinx's *default* cache folder too, so the
  compiles dolfinx starts by itself (the mesh's coordinate element) land
  there as well; every form of ``reference_fem`` also passes
  :data:`JIT_PARAMS` explicitly.

* FFCx marks a compile in progress by creating ``<module>.c`` exclusively and
  a finished one by ``<module>.c.cached``; a process that finds the first
  without the second waits ``timeout`` seconds and then fails.  A compile
  killed half-way (Ctrl-C, SIGKILL of a sweep) therefore leaves an orphan
  that would stall or break every later run.  :func:`compile_lock` serialises
  the compiles of all ``reference_fem`` processes on the cache with an
  ``flock`` (the kernel drops it when its holder dies), and whoever holds the
  lock knows that an orphan ``.c`` is stale and removes it before compiling.

* A compile does not depend on the process that runs it.  FFCx writes the
  basis functions, tabulated by basix at the quadrature points, into the C
  code as constants, and basix's tabulation goes through LAPACK: with two
  OpenBLAS threads the constants differ from one thread's in the 16th digit,
  and a cache filled by such a process (pytest imports numpy before
  ``reference_fem`` can pin one thread) gave the cached solid modal records'
  nearly degenerate bending pair 1e-10 apart from their stored values.  So
  :func:`compile_lock`, which every compile of a run happens under, limits
  BLAS to one thread (threadpoolctl), as the study's case processes run.
* A compile is silent.  FFCx calls ``logging.basicConfig()`` on import and
  CFFI raises the threshold of distutils' log to INFO while it builds; that
  log *is* the root logger (setuptools >= 60), so every first compile printed
  a dozen ``INFO:root:`` gcc lines, also inside a study worker that never
  went through our command line.  :class:`QuietCompiler` drops those records
  at the logger that emits them; everything else on the root logger passes.
"""
from __future__ import annotations

import contextlib
import fcntl
import logging
import os
import time
from pathlib import Path

import dolfinx.jit
from threadpoolctl import threadpool_limits

CACHE_DIR = Path(os.environ.get("REFERENCE_FEM_CACHE",
                                Path(__file__).resolve().parents[1] / ".cache" / "fenics"))
# The timeout only matters for a process that waits on a compile by a process
# *outside* our lock (a foreign dolfinx script on the same folder).
JIT_PARAMS = {"cache_dir": str(CACHE_DIR), "timeout": 600}
FORM_PARAMS: dict = {}

_doc = dolfinx.jit.DOLFINX_DEFAULT_JIT_PARAMETERS["cache_dir"][1]
dolfinx.jit.DOLFINX_DEFAULT_JIT_PARAMETERS["cache_dir"] = (CACHE_DIR, _doc)
dolfinx.jit.DOLFINX_DEFAULT_JIT_PARAMETERS["timeout"] = (JIT_PARAMS["timeout"], "")


class QuietCompiler(logging.Filter):
    """Drop the INFO/DEBUG records of distutils' compile log (gcc command lines, ``running build_ext``)."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno >= logging.WARNING:
            return True
        path = record.pathname.replace(os.sep, "/")
        return "/distutils/" not in path and "/_distutils/" not in path


def _quiet_compiler() -> None:
    root = logging.getLogger()
    if not any(isinstance(f, QuietCompiler) for f in root.filters):
        root.addFilter(QuietCompiler())


_quiet_compiler()


def remove_orphans(cache_dir: Path = CACHE_DIR) -> list[Path]:
    """Delete the leftovers of interrupted compiles: ``.c`` without ``.c.cached``.

    Only call this while holding :func:`compile_lock`.
    """
    removed = []
    for c_file in cache_dir.glob("libffcx_*.c"):
        if not c_file.with_suffix(".c.cached").exists():
            for leftover in (c_file, c_file.with_suffix(".o"),
                             *cache_dir.glob(c_file.stem + ".*.so")):
                with contextlib.suppress(FileNotFoundError):
                    leftover.unlink()
            removed.append(c_file)
    return removed


@contextlib.contextmanager
def compile_lock(comm, cache_dir: Path = CACHE_DIR):
    """Hold the cache's compile lock on rank 0 of ``comm`` while JIT-compiling.

    dolfinx compiles on rank 0 first and lets the other ranks read the cache
    after a collective check, so only rank 0 takes the lock (the others taking
    it too would deadlock against that collective).  Yields the seconds spent
    waiting for the lock.
    """
    waited = 0.0
    handle = None
    if comm.rank == 0:
        cache_dir.mkdir(parents=True, exist_ok=True)
        handle = open(cache_dir / ".reference_fem.lock", "w")
        start = time.perf_counter()
        fcntl.flock(handle, fcntl.LOCK_EX)
        waited = time.perf_counter() - start
        remove_orphans(cache_dir)
    try:
        with threadpool_limits(limits=1, user_api="blas"):   # the tabulated tables: see the module docstring
            yield waited
    finally:
        if handle is not None:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
