"""Homogeneous uniaxial tension of NH and MR blocks against the closed form.

A block ``[0, 1] x [-1/2, 1/2]^2`` is stretched to ``lambda`` along X with
symmetry conditions (u_x = 0 on X = 0, u_y = 0 on Y = -1/2, u_z = 0 on
Z = -1/2) and free lateral faces.  The state is homogeneous,
``F = diag(lambda, s, s)``; the closed form, *with* the penalty, is

    dW/ds (lambda, s) = 0        (free lateral faces: fixes s),
    P_11 = dW/dlambda (lambda, s) (nominal stress = reaction force / area),

with W = sum mu_ij (I1bar - 3)^i (I2bar - 3)^j + k/2 (J - 1)^2.  k/mu = 100
keeps the lateral contraction measurably different from incompressible.
The mixed element must also give p = k (J - 1).
"""
import numpy as np
import pytest
from scipy.optimize import brentq

from reference_helpers import needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]

MATERIALS = {"neo-hookean": {(1, 0): 1.0e6}, "mooney-rivlin": {(1, 0): 0.8e6, (0, 1): 0.2e6, (1, 1): 0.05e6}}
K = 1.0e8


def energy(coefficients, lam, s):
    J = lam * s * s
    I1 = lam ** 2 + 2 * s ** 2
    I2 = 2 * lam ** 2 * s ** 2 + s ** 4
    I1b, I2b = J ** (-2 / 3) * I1, J ** (-4 / 3) * I2
    return sum(mu * (I1b - 3) ** i * (I2b - 3) ** j for (i, j), mu in coefficients.items()) + K / 2 * (J - 1) ** 2


def closed_form(coefficients, lam, h=1e-6):
    dWds = lambda s: (energy(coefficients, lam, s + h) - energy(coefficients, lam, s - h)) / (2 * h)  # noqa
    s = brentq(dWds, 0.3, 1.2, xtol=1e-14)
    P11 = (energy(coefficients, lam + h, s) - energy(coefficients, lam - h, s)) / (2 * h)
    return s, P11


def stretch_block(model, coefficients, element, lam):
    import ufl
    from dolfinx import fem
    from dolfinx.fem import petsc as fem_petsc
    from petsc4py import PETSc
    from reference_fem.formulation import Discretization
    from reference_fem.materials import Material
    from reference_fem.mesh import box_mesh
    from reference_fem.newton import Newton

    bm = box_mesh(1.0, 1.0, 1.0, (1, 1, 1))
    disc = Discretization(bm, element, Material(model, K, 1000.0, coefficients), 4)
    U = disc.U
    mesh = disc.mesh

    def facets(marker):
        from dolfinx.mesh import locate_entities_boundary
        return locate_entities_boundary(mesh, 2, marker)

    def bc(component, marker, value):
        dofs = fem.locate_dofs_topological(U.sub(component), 2, facets(marker))
        return fem.dirichletbc(PETSc.ScalarType(value), dofs, U.sub(component))

    stretch = fem.Constant(mesh, PETSc.ScalarType(0.0))
    end = fem.locate_dofs_topological(U.sub(0), 2, facets(lambda x: np.isclose(x[0], 1.0)))
    bcs = [bc(0, lambda x: np.isclose(x[0], 0.0), 0.0), bc(1, lambda x: np.isclose(x[1], -0.5), 0.0),
           bc(2, lambda x: np.isclose(x[2], -0.5), 0.0), fem.dirichletbc(stretch, end, U.sub(0))]
    residual = ufl.derivative(disc.energy_density(disc.w) * disc.dx, disc.w, ufl.TestFunction(disc.W))
    newton = Newton(disc, residual, bcs, tolerance=1e-10)
    for value in np.linspace(0.0, lam - 1.0, 6)[1:]:
        stretch.value = value
        assert newton.solve(0.0).converged
    # reaction: the internal force summed over the x-dofs of the loaded face
    R = fem_petsc.assemble_vector(newton.R_form)
    R.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    force = mesh.comm.allreduce(float(np.sum(R.array[end[end < len(R.array)]])))
    # lateral stretch from the corner (1, 1/2, 1/2)
    from reference_fem.probes import PointSet
    u = PointSet(disc, [[1.0, 0.5, 0.5]]).displacement()[0]
    return disc, force, 1.0 + u[1] / 1.0


@pytest.mark.parametrize("model,element", [("neo-hookean", "q2-q1"), ("mooney-rivlin", "q1-dg0"),
                                           ("mooney-rivlin", "q2")])
def test_uniaxial_tension_matches_closed_form(model, element):
    coefficients = MATERIALS[model]
    lam = 1.6
    s_exact, P_exact = closed_form(coefficients, lam)
    disc, force, s = stretch_block(model, coefficients, element, lam)
    assert s == pytest.approx(s_exact, rel=1e-7)
    assert force == pytest.approx(P_exact * 1.0, rel=1e-6)
    assert 0.78 < s < 0.80            # nearly incompressible: s close to lam^-1/2 = 0.79
    if disc.mixed:                    # the mixed pressure is k (J - 1)
        p = disc.pressure().x.array
        assert np.allclose(p, K * (lam * s_exact ** 2 - 1), rtol=1e-6)
