"""ANCF: the fully parameterized 24-coordinate beam element with nearly
incompressible hyperelastic materials, volumetric-locking treatments and
multi-layer beams (see ../shared/SPEC.md and README.md).

Modules, after the mathematics they hold:

* :mod:`ancf.shape`       -- shape functions (SPEC 1)
* :mod:`ancf.quadrature`  -- Gauss rules and why their orders
* :mod:`ancf.materials`   -- Mooney-Rivlin family, penalty, St. Venant-Kirchhoff (SPEC 2)
* :mod:`ancf.invariants`  -- invariants of F and their derivatives in e
* :mod:`ancf.kernels`     -- the same per element, compiled (numba), and the backend switch
* :mod:`ancf.volumetric`  -- full, sri and F-bar treatments of the penalty (SPEC 3); the only
  module that reads ``locking.treatment`` (:func:`ancf.volumetric.volumetric_treatment`)
* :mod:`ancf.elastic`     -- the elastic energy, force and tangent of a beam
* :mod:`ancf.beam`        -- layered beams and the coordinate layout (SPEC 4)
* :mod:`ancf.constraints` -- clamp, joints, layer ties, null-space elimination (SPEC 4, 5)
* :mod:`ancf.inertia`     -- mass matrix, gravity, point forces, the end traction
* :mod:`ancf.stress`      -- P, sigma and the treatment's pressure at a point; section resultants (SPEC 10)
* :mod:`ancf.model`       -- a scene's model, composed of only the terms it asks for
* :mod:`ancf.statics`     -- load-stepped Newton with a line search (SPEC 8)
* :mod:`ancf.dynamics`, :mod:`ancf.radau` -- generalized-alpha and Radau IIA (SPEC 5, 6)
* (the scene file schema is the top-level package :mod:`scene`, shared with the solid reference)
* :mod:`ancf.run`, :mod:`ancf.cli` -- running scenes
"""
__version__ = "0.1.0"
