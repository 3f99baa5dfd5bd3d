"""Shape functions of the fully parameterized 24-coordinate ANCF beam element.

SPEC section 1.  Node ``A`` sits at x = 0, node ``B`` at x = l; each carries
[r, r_x, r_y, r_z].  With xi = x/l, eta = y/l, zeta = z/l the eight scalar
shape functions are

    s1 = 1 - 3 xi^2 + 2 xi^3      s2 = l (xi - 2 xi^2 + xi^3)
    s3 = l (eta - xi eta)         s4 = l (zeta - xi zeta)
    s5 = 3 xi^2 - 2 xi^3          s6 = l (-xi^2 + xi^3)
    s7 = l xi eta                 s8 = l xi zeta

and r(x, y, z) = sum_k s_k E_k, where ``E`` (8 x 3) holds the element's
coordinates as eight 3-vectors [r_A, r_xA, r_yA, r_zA, r_B, r_xB, r_yB, r_zB].
This "slot" layout is used throughout: S = [s1 I, ..., s8 I] never has to be
formed, because every operator acts on the three components alike.

For the straight reference configuration dr0/dx_local = I, so the
deformation gradient at a point is F = E^T G with G = ds/d(x, y, z) (8 x 3).
"""
from __future__ import annotations

import numpy as np


def shape_values(x, y, z, l):
    """s_k at local points: arrays x, y, z (any common shape) -> (..., 8)."""
    xi = np.asarray(x, float) / l
    y = np.asarray(y, float)
    z = np.asarray(z, float)
    xi, y, z = np.broadcast_arrays(xi, y, z)
    return np.stack([
        1 - 3 * xi**2 + 2 * xi**3,
        l * (xi - 2 * xi**2 + xi**3),
        y * (1 - xi),
        z * (1 - xi),
        3 * xi**2 - 2 * xi**3,
        l * (-xi**2 + xi**3),
        y * xi,
        z * xi,
    ], axis=-1)


def shape_gradients(x, y, z, l):
    """ds_k/d(x, y, z) at local points -> (..., 8, 3)."""
    xi = np.asarray(x, float) / l
    y = np.asarray(y, float)
    z = np.asarray(z, float)
    xi, y, z = np.broadcast_arrays(xi, y, z)
    zero = np.zeros_like(xi)
    d_dx = [(-6 * xi + 6 * xi**2) / l, 1 - 4 * xi + 3 * xi**2, -y / l, -z / l,
            (6 * xi - 6 * xi**2) / l, -2 * xi + 3 * xi**2, y / l, z / l]
    d_dy = [zero, zero, 1 - xi, zero, zero, zero, xi, zero]
    d_dz = [zero, zero, zero, 1 - xi, zero, zero, zero, xi]
    return np.stack([np.stack(d_dx, -1), np.stack(d_dy, -1), np.stack(d_dz, -1)], axis=-1)


def deformation_gradient(E, G):
    """F_ij = sum_k E_ki G_kj for element coordinates ``E`` (n, 8, 3) and
    shape gradients ``G`` (q, 8, 3): returns (n, q, 3, 3), as one matrix product."""
    n, q = E.shape[0], G.shape[0]
    F = np.swapaxes(E, 1, 2).reshape(3 * n, 8) @ G.transpose(1, 0, 2).reshape(8, 3 * q)
    # a contiguous copy: numpy's elementwise arithmetic on (n, q, 3, 3) views with permuted
    # strides is 20-30x slower than on contiguous arrays
    return np.ascontiguousarray(F.reshape(n, 3, q, 3).transpose(0, 2, 1, 3))
