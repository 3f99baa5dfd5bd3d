"""Shared helpers of the reference_fem tests (not a test module)."""
from __future__ import annotations

import os
import pytest

try:
    import dolfinx  # noqa: F401
    HAVE_DOLFINX = True
except ImportError:          # pragma: no cover - the solid tests skip without it
    HAVE_DOLFINX = False

needs_dolfinx = pytest.mark.skipif(not HAVE_DOLFINX, reason="dolfinx is not importable")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENES = os.path.join(ROOT, "studies", "scenes")
MPI_ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}
