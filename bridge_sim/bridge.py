"""The bridge: two planar trusses or girders joined by a rigid, simply supported floor (R-447 §2.1, §2.3, §3).

``BridgeModel`` assembles the mass, stiffness and damping matrices of both planes (eq. 1), applies
the supports, optionally condenses to the vertical DOFs (§3), and gives the matrices that recover
joint displacements and member forces from the DOF vector. Vertical displacement is up positive.
"""
import hashlib
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from . import condensation, elements
from .errors import InputError
from .units import show

PLANES = ("near", "far")
# solver.condense -> the reduction onto the vertical DOFs (bridge_sim.condensation)
CONDENSATIONS = {"vertical": "guyan", "vertical_irs": "irs", "vertical_modal": "modal"}


@dataclass
class Modes:
    frequencies: np.ndarray   # Hz, ascending
    shapes: np.ndarray        # (n_dof, n_modes), mass-normalised


def _far_id(i, offset, prefix):
    if offset is None:
        return f"{prefix}{i}"
    try:
        return str(int(i) + int(offset))
    except ValueError:
        return f"{prefix}{i}"


class BridgeModel:
    def __init__(self, spec, condense="none", damping=None):
        self.spec = spec
        self.kind = spec.kind
        self.plane_spacing = spec.plane_spacing
        if not spec.members:
            raise InputError(spec.file, "members", "the bridge has no members")
        self._jindex = {j.id: k for k, j in enumerate(spec.joints)}
        self._comps = 2                               # truss: (u, v); girder: (v, θ)
        self._vcomp = 1 if self.kind == "truss" else 0
        fixed = self._constraints()
        self._number(fixed)
        K, R = self._assemble()
        Mdiag = self._lump_mass()
        self._check_supported(K, spec)
        Jv, Ju = self._output_maps()
        self._condense(K, Mdiag, Jv, Ju, R, condense)
        self._identities()
        self._deck()
        self._modes = None
        self.C = self._damping(damping)

    # ------------------------------------------------------------------ the steps of __init__
    def _constraints(self):
        """Fixed DOFs (plane, joint, component) of the supports: a pin holds u and v (a girder's
        joint, v), a roller v."""
        fixed = np.zeros((2, len(self.spec.joints), self._comps), bool)
        for jid, kind in self.spec.supports:
            k = self._jindex[jid]
            if self.kind == "truss":
                fixed[:, k, 1] = True
                if kind == "pin":
                    fixed[:, k, 0] = True
            else:
                fixed[:, k, 0] = True
        return fixed

    def _number(self, fixed):
        """DOF numbering over both planes: dof_of[plane, joint, component] is the free DOF's index or -1."""
        free_index = -np.ones(fixed.size, int)
        free_index[~fixed.ravel()] = np.arange((~fixed).sum())
        self.dof_of = free_index.reshape(fixed.shape)
        self.n_full = int((~fixed).sum())

    def _assemble(self):
        """Stiffness K over the free DOFs of both planes, and the member-force rows R (both planes
        share the geometry; areas may differ on the far plane). Keeps each member's mass for
        _lump_mass."""
        spec, joints, members, n = self.spec, self.spec.joints, self.spec.members, self.n_full
        jindex = self._jindex
        xi = np.array([joints[jindex[m.start]].x for m in members])
        yi = np.array([joints[jindex[m.start]].y for m in members])
        xj = np.array([joints[jindex[m.end]].x for m in members])
        yj = np.array([joints[jindex[m.end]].y for m in members])
        a, b = np.array([jindex[m.start] for m in members]), np.array([jindex[m.end] for m in members])
        K = np.zeros((n, n))
        R_rows, self._member_mass = [], []
        self._far_areas = far_areas = {str(k): v for k, v in (spec.far_plane.get("areas", {}) if spec.far_plane else {}).items()}
        for p in range(2):
            dofs = np.concatenate([self.dof_of[p, a], self.dof_of[p, b]], axis=1)   # (m, 4)
            if self.kind == "truss":
                L, c, s = elements.bar_geometry(xi, yi, xj, yj)
                if np.any(L <= 0):
                    bad = members[int(np.argmin(L))].id
                    raise InputError(spec.file, f"members.{bad}", "member has zero length (its joints coincide)")
                E = np.array([m.E for m in members])
                A = np.array([far_areas.get(m.id, m.A) if p == 1 else m.A for m in members])
                K += elements.assemble(elements.bar_stiffness(L, c, s, E, A), dofs, n)
                R_rows.append(elements.scatter_rows(elements.bar_force_rows(L, c, s, E, A), dofs, n))
                self._member_mass.append(np.array([m.density for m in members]) * A * L)
            else:
                L = xj - xi
                EI = np.array([m.EI for m in members])
                K += elements.assemble(elements.beam_stiffness(L, EI), dofs, n)
                R_rows.append(elements.scatter_rows(elements.beam_midspan_moment_rows(L, EI), dofs, n))
                self._member_mass.append(np.array([m.mass_per_length for m in members]) * L)
        self._ends = a, b
        return K, np.vstack(R_rows)

    def _lump_mass(self):
        """Joint masses per plane (joint_mass) and the diagonal of the lumped mass matrix."""
        spec, joints, n = self.spec, self.spec.joints, self.n_full
        a, b = self._ends
        mass = np.zeros((2, len(joints)))
        for p in range(2):
            np.add.at(mass[p], a, self._member_mass[p] / 2)      # §2.1: half of each member to each end
            np.add.at(mass[p], b, self._member_mass[p] / 2)
            mass[p] += np.array([j.mass for j in joints])
        self._deck_k = deck_k = np.array([self._jindex[d] for d in spec.deck_joints])
        mass[:, deck_k] += spec.floor_mass / (2 * len(deck_k))   # §2.1: floor mass shared equally among loaded joints
        self.joint_mass = mass
        Mdiag = np.zeros(n)
        for p in range(2):
            for comp in range(self._comps):
                if self.kind == "girder" and comp == 1:
                    continue                                     # no rotatory inertia (§3)
                d = self.dof_of[p, :, comp]
                Mdiag[d[d >= 0]] += mass[p, d >= 0]
        del self._member_mass, self._ends
        return Mdiag

    def _output_maps(self):
        """Rows that pick each joint's vertical (Jv) and horizontal (Ju) displacement from the full DOFs."""
        nj, n = len(self.spec.joints), self.n_full
        Jv = np.zeros((2 * nj, n))
        Ju = np.zeros((2 * nj, n))
        for p in range(2):
            for k in range(nj):
                d = self.dof_of[p, k, self._vcomp]
                if d >= 0:
                    Jv[p * nj + k, d] = 1.0
                if self.kind == "truss" and self.dof_of[p, k, 0] >= 0:
                    Ju[p * nj + k, self.dof_of[p, k, 0]] = 1.0
        return Jv, Ju

    def _condense(self, K, Mdiag, Jv, Ju, R, condense):
        """The working system: condensed to the vertical DOFs (§3: static Guyan, iterated IRS or modal,
        condensation.py) when asked, and always for girders, whose rotations carry no mass (§3); else
        the full free DOFs."""
        n = self.n_full
        self.condensed = condense != "none"
        method = CONDENSATIONS.get(condense)
        if self.condensed and method is None:
            raise ValueError(f"condense={condense!r}: expected one of {', '.join(('none',) + tuple(CONDENSATIONS))}")
        M = np.diag(Mdiag)
        vmask = np.zeros(n, bool)
        for p in range(2):
            d = self.dof_of[p, :, self._vcomp]
            vmask[d[d >= 0]] = True
        if self.condensed and self.kind == "truss":
            T = condensation.transformation(method, K, M, vmask)
        elif self.kind == "girder":
            # Girders always condense rotations for the dynamic system: they carry no mass (§3), so
            # static condensation is exact for them.
            T = condensation.guyan(K, vmask)
        else:
            T = np.eye(n)
        self.T = T
        self.K = T.T @ K @ T
        self.M = T.T @ M @ T
        self.K = 0.5 * (self.K + self.K.T)
        self.M = 0.5 * (self.M + self.M.T)
        self.n = self.K.shape[0]
        self.Jv = Jv @ T
        self.Ju = Ju @ T
        self.R = R @ T
        self.K_full, self.M_full = K, M
        if self.n == 0:
            raise InputError(self.spec.file, "supports", "no vertical DOF is free: every deck joint is a support")
        # A dynamic reduction (IRS, SEREP) is not the static condensation: its stiffness and its
        # slave shapes differ from the full model's statics. Its statics come from the static
        # condensation on the same masters, T_s = guyan (exact for loads at the masters, which the
        # wheel loads are), and its responses are corrected to them (response_map, rate_maps).
        self.corrected = self.kind == "truss" and method in ("irs", "modal")
        if self.corrected:
            Ts = condensation.guyan(K, vmask)
            Ks = Ts.T @ K @ Ts
            self.K_static = 0.5 * (Ks + Ks.T)
            self.R_static, self.Ju_static = R @ Ts, Ju @ Ts
        else:
            self.K_static, self.R_static, self.Ju_static = self.K, self.R, self.Ju

    def _identities(self):
        """Ids, planes, positions, kinds and section properties of the joints and members, near plane first."""
        spec, joints, members = self.spec, self.spec.joints, self.spec.members
        nj, nm = len(joints), len(members)
        self.joint_ids = [j.id for j in joints] + [_far_id(j.id, spec.far_joint_offset, "F") for j in joints]
        self.joint_planes = ["near"] * nj + ["far"] * nj
        self.joint_x = np.array([j.x for j in joints] * 2)
        self.joint_y = np.array([j.y for j in joints] * 2)
        self.member_ids = [m.id for m in members] + [_far_id(m.id, spec.far_member_offset, "F") for m in members]
        self.member_kinds = [m.kind for m in members] * 2
        self.member_planes = ["near"] * nm + ["far"] * nm
        self.member_start = [m.start for m in members] + [_far_id(m.start, spec.far_joint_offset, "F") for m in members]
        self.member_end = [m.end for m in members] + [_far_id(m.end, spec.far_joint_offset, "F") for m in members]
        if self.kind == "truss":
            self.member_area = np.array([m.A for m in members] + [self._far_areas.get(m.id, m.A) for m in members])
            self.stress_divisor = self.member_area
        else:
            self.member_area = np.zeros(2 * nm)
            S = np.array([m.section_modulus for m in members] * 2)
            self.stress_divisor = np.where(S > 0, S, np.nan)
        if len(set(self.joint_ids)) != len(self.joint_ids):
            raise InputError(spec.file, "numbering.far_joint_offset", "far-plane joint ids collide with near-plane ids")
        if len(set(self.member_ids)) != len(self.member_ids):
            raise InputError(spec.file, "numbering.far_member_offset", "far-plane member ids collide with near-plane ids")
        for key, wanted, ids in (("members", spec.report_members, self.member_ids), ("joints", spec.report_joints, self.joint_ids)):
            missing = [w for w in wanted if w not in set(ids)]
            if missing:
                raise InputError(spec.file, f"report.{key}", f"no {key[:-1]} {show(missing[0])} in bridge {show(spec.name)}")

    def _deck(self):
        """The loaded chord: its joints' x, and the rows of Jv (near plane first) and the DOF of each."""
        nj, deck_k = len(self.spec.joints), self._deck_k
        self.deck_x = np.array([self.spec.joints[k].x for k in deck_k])
        self.deck_y = float(self.spec.joints[deck_k[0]].y)          # rail level (m, up positive)
        self.n_deck = self.deck_x.size
        self.deck_rows = np.stack([deck_k, nj + deck_k])           # (2, n_deck) rows into Jv
        self.Jdeck = np.vstack([self.Jv[deck_k], self.Jv[nj + deck_k]])   # (2 n_deck, n): near first
        # Deck joints' vertical displacements are DOFs of the working system (vertical DOFs are
        # always retained): the DOF of each, or -1 at a support.
        self.deck_dofs = np.array([int(np.argmax(r)) if r.any() else -1 for r in self.Jdeck], np.int64)
        for r, d in zip(self.Jdeck, self.deck_dofs):
            assert d < 0 or (np.isclose(r[d], 1.0) and np.count_nonzero(r) == 1)

    # ------------------------------------------------------------------
    def _check_supported(self, K, spec):
        """A mechanism or unsupported structure has a singular stiffness: refuse it, naming the joint.

        The test is scale-aware: K is scaled to a unit diagonal, S = D K D with D = diag(K)^-1/2,
        and factorised (Cholesky). The pivots of S lie between its least eigenvalue and 1, and one of
        them vanishes (to rounding) exactly where a free motion exists. A long, well supported girder
        has a tiny least eigenvalue (it falls as the element count to the fourth) but pivots near 1.
        """
        if K.shape[0] == 0:
            raise InputError(spec.file, "supports", "every DOF is fixed")
        dof = self._singular_dof(K)
        if dof is not None:
            p, k, comp = [int(x[0]) for x in np.nonzero(self.dof_of == dof)]
            names = ("u", "v") if self.kind == "truss" else ("v", "θ")
            jid = spec.joints[k].id
            raise InputError(spec.file, "supports",
                             f"the structure is a mechanism or unsupported (singular stiffness); the free motion is largest at "
                             f"joint {jid} ({PLANES[p]} plane, {names[comp]}): check supports and members there")

    PIVOT_TOL = 1e-9

    @classmethod
    def _singular_dof(cls, K):
        """The DOF where the free motion of a singular stiffness K is largest, or None if K is regular.

        A DOF with no stiffness is that DOF. Else the Cholesky factorisation of the diagonally scaled
        S = D K D meets its first pivot below PIVOT_TOL (or breaks down) at some DOF k: the leading block up
        to k then has the null vector x = [-S11^-1 s1k; 1], which (padded with zeros) is a free
        motion of the whole structure since S is positive semi-definite; D x is that motion in K's units.
        """
        d = np.diag(K).copy()
        if not np.all(d > 0):
            return int(np.argmin(d))
        s = 1.0 / np.sqrt(d)
        S = K * s[:, None]
        S *= s[None, :]
        c, info = sla.lapack.dpotrf(S, lower=1, clean=0, overwrite_a=1)
        done = info - 1 if info > 0 else K.shape[0]          # pivots computed before any breakdown
        small = np.flatnonzero(np.diag(c)[:done] ** 2 < cls.PIVOT_TOL)
        if small.size:
            k = int(small[0])
        elif info > 0:
            k = done
        else:
            return None
        S = K[:k + 1, :k + 1] * s[:k + 1, None] * s[None, :k + 1]
        x = np.ones(k + 1)
        if k:
            x[:k] = -sla.cho_solve((np.tril(c[:k, :k]), True), S[:k, k])
        return int(np.argmax(np.abs(x * s[:k + 1])))

    def _damping(self, damping):
        if damping is None or damping.model == "none":
            return np.zeros_like(self.K)
        f = self.modes().frequencies
        w1 = 2 * np.pi * f[0]
        if damping.model == "proportional":
            # Eq. (1): C = a ω1 M. With a = 2ζ1 this gives modal damping ratio ζ1 in the first mode.
            return 2 * damping.ratio * w1 * self.M
        wa, wb = (2 * np.pi * np.array(damping.frequencies))
        zeta = damping.ratio
        alpha = 2 * zeta * wa * wb / (wa + wb)
        beta = 2 * zeta / (wa + wb)
        return alpha * self.M + beta * self.K

    def modes(self, count=None):
        """Natural frequencies (Hz) and mass-normalised mode shapes of the working system."""
        if self._modes is None:
            w2, V = sla.eigh(self.K, self.M)
            w2 = np.clip(w2, 0, None)
            self._modes = Modes(np.sqrt(w2) / (2 * np.pi), V)
        if count is None:
            return self._modes
        return Modes(self._modes.frequencies[:count], self._modes.shapes[:, :count])

    def geometry_hash(self):
        """16 hex digits identifying this model's ids and geometry: joint ids, planes and
        coordinates, member ids, kinds, planes, end joints and areas, the plane spacing and the
        name. Every message whose arrays follow this model's order carries it (docs/ros.md), so a
        consumer can tell which model a message belongs to. Floats enter exactly (``float.hex``)."""
        h = hashlib.sha256()
        for part in (self.spec.name, f"{self.kind}", float(self.plane_spacing).hex(),
                     self.joint_ids, self.joint_planes, [float(v).hex() for v in self.joint_x],
                     [float(v).hex() for v in self.joint_y], self.member_ids, self.member_kinds,
                     self.member_planes, self.member_start, self.member_end,
                     [float(v).hex() for v in self.member_area]):
            h.update(repr(part).encode())
            h.update(b"\x00")
        return h.hexdigest()[:16]

    @property
    def omega_max(self):
        return 2 * np.pi * self.modes().frequencies[-1]

    # ------------------------------------------------------------------ responses
    def response_map(self):
        """The one linear map from DOF displacements to every response, transposed for ``D @ map``:
        (n, 2 nj + nm), columns [joint deflection (down +, as R-447 prints it) | member force |
        joint x displacement], nj joints and nm members of both planes (built once).

        Full model, Guyan and girders: the kinematic map [−Jv; R; Ju] (of D expanded by T). A dynamic
        reduction (IRS, SEREP: ``corrected``) adds the static correction of the mode-acceleration
        method: with F = K D + C V + M A the load the working system is in equilibrium with, the
        response is that of the full model's static solution under F plus the reduced model's own
        dynamic part, r = Rs Ks⁻¹ F + Rt (D − K⁻¹ F) (Rs, Ks: the static condensation; Rt: through T).
        This map is D's share, Rs Ks⁻¹ K; :meth:`rate_maps` give V's and A's. A state at rest
        (V = A = 0) gets the full model's statics exactly, whatever the reduction."""
        m = getattr(self, "_response_map", None)
        if m is None:
            if self.corrected:
                m = self._output_rows(static=True) @ sla.cho_solve(self._static_factor(), self.K)
            else:
                m = self._output_rows()
            m = self._response_map = np.ascontiguousarray(m.T)
        return m

    def _output_rows(self, static=False):
        """[−Jv; R; Ju]: the responses of the DOFs expanded by T, or by the static condensation."""
        return np.vstack([-self.Jv, self.R_static, self.Ju_static] if static else [-self.Jv, self.R, self.Ju])

    def rate_maps(self):
        """(V map, A map), each (n, 2 nj + nm) like :meth:`response_map`, of a ``corrected`` model:
        G C and G M transposed, G = Rs Ks⁻¹ − Rt K⁻¹, the velocities' and accelerations' share of
        the static correction; None for a model whose responses are D's alone."""
        if not self.corrected:
            return None
        m = getattr(self, "_rate_maps", None)
        if m is None:
            eye = np.eye(self.n)
            G = (self._output_rows(static=True) @ sla.cho_solve(self._static_factor(), eye)
                 - self._output_rows() @ sla.cho_solve(self._factor(), eye))
            m = self._rate_maps = (np.ascontiguousarray((G @ self.C).T), np.ascontiguousarray((G @ self.M).T))
        return m

    def response(self, D, count=None, rates=None):
        """Responses of DOF displacements D (..., n): (..., k), the first `count` columns of
        :meth:`response_map` (default: all; len(joint_ids) + len(member_ids): deflections and forces).
        rates: the DOF velocities and accelerations (V, A) of the same state, which a ``corrected``
        model's responses depend on too (:meth:`rate_maps`); without them D is taken at rest."""
        from .integrators import rowdot          # row by row: a case's bits do not depend on its batch
        cols = getattr(self, "_response_cols", None)
        if cols is None or cols[0] != count:
            maps = (self.response_map(),) + (self.rate_maps() or ())
            self._response_cols = cols = (count, [m if count is None else np.ascontiguousarray(m[:, :count])
                                                  for m in maps])
        maps = cols[1]
        out = rowdot(D, maps[0])
        if self.corrected and rates is not None:
            out += rowdot(rates[0], maps[1])
            out += rowdot(rates[1], maps[2])
        return out

    def split_response(self, out):
        """(joint deflection, joint x displacement, member force, member stress) of responses (..., k)."""
        nj, nm = len(self.joint_ids), len(self.member_ids)
        force = out[..., nj:nj + nm]
        return out[..., :nj], out[..., nj + nm:], force, self.member_stress(force)

    def joint_deflection(self, D, rates=None):
        """Vertical deflection, down positive (as R-447 prints it), for DOF vectors D (..., n)
        (rates: as in :meth:`response`)."""
        return self.response(D, len(self.joint_ids), rates)

    def member_force(self, D, rates=None):
        """Axial force (truss, N, tension positive) or midpoint sagging moment (girder, N m)."""
        return self.split_response(self.response(D, len(self.joint_ids) + len(self.member_ids), rates))[2]

    def member_stress(self, force):
        return force / self.stress_divisor

    def _factor(self):
        cho = getattr(self, "_cho", None)
        if cho is None:
            cho = self._cho = sla.cho_factor(self.K)
        return cho

    def _static_factor(self):
        if not self.corrected:
            return self._factor()
        cho = getattr(self, "_cho_static", None)
        if cho is None:
            cho = self._cho_static = sla.cho_factor(self.K_static)
        return cho

    def static(self, F):
        """Static solution K D = F of the working system for F (..., n) (a dynamic reduction's own
        equilibrium: the state a run starts from)."""
        return sla.cho_solve(self._factor(), np.asarray(F).T).T

    def exact_static(self, F):
        """The full model's static displacements at the DOFs of the working system under loads F
        (..., n) at them: Ks D = F with the static condensation Ks (K itself unless ``corrected``).
        With R_static and Ju_static they give the full model's member forces and x displacements."""
        return sla.cho_solve(self._static_factor(), np.asarray(F).T).T
