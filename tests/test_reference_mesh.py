"""gmsh box meshes: structured hexahedra (or tetrahedra), tags, grading."""
import numpy as np
import pytest

from reference_helpers import needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]


def test_structured_hexahedra_with_tags_and_grading():
    from reference_fem.mesh import CLAMP, TIP, box_mesh
    bm = box_mesh(1.0, 0.04, 0.02, (10, 4, 2), grading=1.2)
    mesh = bm.mesh
    assert mesh.topology.cell_type.name == "hexahedron"
    assert mesh.comm.allreduce(mesh.topology.index_map(3).size_local) == 10 * 4 * 2
    x = mesh.geometry.x
    assert np.allclose(mesh.comm.allreduce(x.min(axis=0).min()), -0.02)
    assert np.isclose(x[:, 0].max(), 1.0) and np.isclose(x[:, 1].min(), -0.02) and np.isclose(x[:, 2].max(), 0.01)
    stations = np.unique(np.round(x[:, 0], 9))
    lengths = np.diff(stations)
    assert np.allclose(lengths[1:] / lengths[:-1], 1.2)            # finer at the clamp
    n_clamp = mesh.comm.allreduce(len(bm.facet_tags.find(CLAMP)))
    n_tip = mesh.comm.allreduce(len(bm.facet_tags.find(TIP)))
    assert n_clamp == n_tip == 4 * 2
    assert np.all(np.isclose(x[mesh.geometry.dofmap.array][:, 0].min(), 0.0))


def test_tetrahedra_and_a_tetrahedral_run():
    from scene import load_scene
    from reference_fem.mesh import box_mesh
    from reference_fem.run import run_scene
    bm = box_mesh(1.0, 0.04, 0.04, (4, 1, 1), cell="tetrahedron")
    assert bm.mesh.topology.cell_type.name == "tetrahedron"
    assert bm.mesh.topology.index_map(3).size_global == 4 * 6
    import os
    from reference_helpers import SCENES
    result = run_scene(load_scene(os.path.join(SCENES, "cantilever.toml"),
                                  ["reference.cell=tetrahedron", "reference.divisions=[4,1,1]"]))
    assert result["converged"]
    assert -1.0 < result["tip_displacement"][0] < -0.6 and -1.0 < result["tip_displacement"][1] < -0.8
