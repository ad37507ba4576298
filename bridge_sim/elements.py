"""Element matrices as small pure functions over arrays, and one generic assembly routine.

Truss planes use axial bars with two DOFs per joint (longitudinal u, vertical v); girder planes use
Euler–Bernoulli beams with (v, θ) per node (R-447 §2.1). Lumped mass: half of each member's mass to
each end joint (§2.1).
"""
import numpy as np


def bar_geometry(xi, yi, xj, yj):
    """Length and direction cosines of bars (arrays)."""
    dx, dy = xj - xi, yj - yi
    L = np.hypot(dx, dy)
    return L, dx / L, dy / L


def bar_stiffness(L, c, s, E, A):
    """Global stiffness of planar bars, DOF order (u_i, v_i, u_j, v_j): shape (m, 4, 4)."""
    t = np.stack([-c, -s, c, s], axis=-1)                      # axial elongation per unit DOF
    return (E * A / L)[:, None, None] * t[:, :, None] * t[:, None, :]


def bar_force_rows(L, c, s, E, A):
    """Axial force (tension positive) per unit DOF (u_i, v_i, u_j, v_j): shape (m, 4)."""
    return (E * A / L)[:, None] * np.stack([-c, -s, c, s], axis=-1)


def beam_stiffness(L, EI):
    """Euler–Bernoulli beam stiffness, DOF order (v_i, θ_i, v_j, θ_j): shape (m, 4, 4)."""
    L = np.asarray(L, float)
    k = np.empty((L.size, 4, 4))
    L2 = L * L
    k[:, 0] = np.stack([12 + 0 * L, 6 * L, -12 + 0 * L, 6 * L], -1)
    k[:, 1] = np.stack([6 * L, 4 * L2, -6 * L, 2 * L2], -1)
    k[:, 2] = np.stack([-12 + 0 * L, -6 * L, 12 + 0 * L, -6 * L], -1)
    k[:, 3] = np.stack([6 * L, 2 * L2, -6 * L, 4 * L2], -1)
    return (EI / L**3)[:, None, None] * k


def beam_midspan_moment_rows(L, EI):
    """Sagging bending moment at each element's midpoint per unit DOF (v_i, θ_i, v_j, θ_j).

    With no load inside the element the moment is linear, so the midpoint value is the mean of the
    end moments: sagging M_i = -(end moment i), M_j = +(end moment j) from f = k u.
    """
    k = beam_stiffness(L, EI)
    return 0.5 * (-k[:, 1, :] + k[:, 3, :])


def assemble(element_matrices, dofs, n):
    """Sum element matrices (m, k, k) into a dense (n, n) matrix; dofs (m, k) are global indices, -1 = fixed."""
    m, k, _ = element_matrices.shape
    rows = np.repeat(dofs, k, axis=1).ravel()
    cols = np.tile(dofs, (1, k)).ravel()
    vals = element_matrices.reshape(m, k * k).ravel()
    keep = (rows >= 0) & (cols >= 0)
    out = np.zeros(n * n)
    np.add.at(out, rows[keep] * n + cols[keep], vals[keep])
    return out.reshape(n, n)


def scatter_rows(element_rows, dofs, n):
    """Element row vectors (m, k) over element DOFs -> (m, n) rows over global DOFs."""
    m, k = element_rows.shape
    out = np.zeros((m, n))
    r = np.repeat(np.arange(m), k)
    c = dofs.ravel()
    keep = c >= 0
    np.add.at(out, (r[keep], c[keep]), element_rows.ravel()[keep])
    return out
