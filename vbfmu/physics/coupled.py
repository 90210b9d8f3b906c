"""The coupled vehicle-bridge system (seed Task 2, eqs. 46-62, generalized), numpy only.

Coordinates ``q_a = [q_1 .. q_n, u_1 .. u_nv]``: the bridge's assumed-mode coordinates and
the vehicle DOFs. With contact j at ``x_j(t) = x_ref0 + offset_j + v t`` on the span, its
tire (spring k_j, damper c_j, on vehicle DOF d_j) acts between ``u_dj`` and the ground::

    g_j   = phi(x_j) q + r(x_j)                                 (deflection + road)
    g_j'  = phi(x_j) q' + [convective] v phi'(x_j) q + v r'(x_j)
    F_j   = P_j - k_j (u_dj - g_j) - c_j (u_dj' - g_j')         (compression positive)

``P_j = preload_j + [gravity] weight_j``. Off the span the contact rides on rigid ground
(``phi = 0`` there). The equations of motion are

    M_a q_a'' + C_a(t) q_a' + K_a(t) q_a = Q_a(t)

    M_a = diag(M_b, M_v)
    K_a = [[K_b + sum k phi^T phi + [conv] sum c v phi^T phi',  -sum k phi^T e_j^T],
           [-sum k e_j phi - [conv] sum c v e_j phi',           K_v + sum k e_j e_j^T]]
    C_a = [[C_b + sum c phi^T phi,   -sum c phi^T e_j^T],
           [-sum c e_j phi,           C_v + sum c e_j e_j^T]]
    Q_a = [-sum phi^T (P_j + k_j r_j + c_j v r_j'),  sum e_j (k_j r_j + c_j v r_j')]

where ``e_j`` is the unit vector of DOF d_j (zero for a pure moving force). For the seed
(two contacts, no road, no gravity, no convective term) this is eqs. (51), (56), (60).

:func:`assemble` builds these dense matrices (for analyses, tests and the benchmark's
baseline). :class:`ModalSystem` is the fast form used by the monolithic solver: the bridge
in its own mass-normalized modal coordinates ``q = V eta`` (``V^T M_b V = I``,
``V^T K_b V = diag(omega^2)``, bridge damping ``diag(2 zeta omega)``), each contact a
rank-one term evaluated as a row ``psi_j = phi(x_j) V``: no n x n matrix is formed or
factored per evaluation, M_v is inverted once.
"""

from __future__ import annotations

import numpy as np

from .bridge import Bridge
from .contact import ContactKinematics, contact_rows
from .road import RoadProfile
from .vehicle import LinearVehicle


class CoupledModel:
    """The data of a coupled run that every solver shares.

    Parameters
    ----------
    vehicle : LinearVehicle
    bridge : Bridge or None
        ``None``: the vehicle runs on rigid ground.
    speed : float
        Vehicle speed v [m/s].
    x_ref0 : float
        Vehicle reference point at t = 0 [m].
    gravity : bool
        Vehicle weight as moving loads on the bridge.
    convective : bool
        Keep ``v dw/dx`` in the tire damper's relative velocity.
    road : RoadProfile or None
        Road profile under the contacts (on the deck or on rigid ground).
    """

    def __init__(self, vehicle: LinearVehicle, bridge: Bridge | None, speed: float,
                 x_ref0: float = 0.0, gravity: bool = False, convective: bool = False,
                 road: RoadProfile | None = None):
        self.vehicle = vehicle
        self.bridge = bridge
        self.v = float(speed)
        self.x_ref0 = float(x_ref0)
        self.gravity = bool(gravity)
        self.convective = bool(convective)
        self.road = road
        self.n = bridge.n if bridge is not None else 0
        self.nv = vehicle.nv
        self.nc = vehicle.nc
        self.offsets = vehicle.offsets
        self.kinematics = ContactKinematics(self.x_ref0, tuple(self.offsets), self.v)
        self.tyres = vehicle.tyre_map(self.gravity)
        self.k = vehicle.k_tire
        self.c = vehicle.c_tire
        self.S = vehicle.contact_selector()
        self.P = self.tyres.F0

    # -- contacts ------------------------------------------------------------------------
    def positions(self, t) -> np.ndarray:
        """Contact positions x_j(t) [m]: shape (nc,), or (nt, nc) for times (nt,)."""
        return self.kinematics.positions(t)

    def rows(self, x) -> tuple[np.ndarray, np.ndarray]:
        """``phi(x_j)`` and ``phi'(x_j)`` rows [-], [1/m], zero off the span, (nc, n)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if self.bridge is None:
            z = np.zeros((x.size, 0))
            return z, z
        return contact_rows(self.bridge.basis, x)

    def road_motion(self, x) -> tuple[np.ndarray, np.ndarray]:
        """Road elevation r(x_j) [m] and the velocity v r'(x_j) [m/s] it imposes."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if self.road is None:
            return np.zeros_like(x), np.zeros_like(x)
        r, rd = self.road.motion(x, self.v)
        return np.asarray(r, dtype=float), np.asarray(rd, dtype=float)

    def ground(self, t, q, qd):
        """Ground displacement g_j [m] and the velocity g_j' [m/s] the tire damper sees.

        ``t`` is a time [s] with ``q``, ``qd`` the bridge basis coordinates, shape (n,),
        giving shape (nc,); or times, shape (nt,), with ``q``, ``qd`` of shape (nt, n),
        giving (nt, nc). ``q``, ``qd`` are ignored without a bridge.
        """
        scalar = np.ndim(t) == 0
        t = np.atleast_1d(np.asarray(t, dtype=float))
        x = self.positions(t)  # (nt, nc)
        r, rd = self.road_motion(x.ravel())
        g = r.reshape(x.shape).copy()
        gd = rd.reshape(x.shape).copy()
        if self.n:
            q = np.asarray(q, dtype=float).reshape(t.size, self.n)
            qd = np.asarray(qd, dtype=float).reshape(t.size, self.n)
            for j in range(self.nc):
                Phi, dPhi = self.rows(x[:, j])
                g[:, j] += np.einsum("ti,ti->t", Phi, q)
                gd[:, j] += np.einsum("ti,ti->t", Phi, qd)
                if self.convective:
                    gd[:, j] += self.v * np.einsum("ti,ti->t", dPhi, q)
        return (g[0], gd[0]) if scalar else (g, gd)

    def contact_forces(self, t, q, qd, u, ud) -> np.ndarray:
        """Contact forces F_j [N], compression positive: shape (nc,), or (nt, nc) for
        times ``t`` of shape (nt,) with states stacked by row (see :meth:`ground`)."""
        g, gd = self.ground(t, q, qd)
        return self.vehicle.contact_forces(u, ud, g, gd, self.gravity)

    # -- dense matrices ------------------------------------------------------------------
    def mass_matrix(self) -> np.ndarray:
        """Constant M_a = diag(M_b, M_v) [kg], shape (n + nv, n + nv)."""
        N = self.n + self.nv
        M = np.zeros((N, N))
        if self.n:
            M[: self.n, : self.n] = self.bridge.M
        M[self.n :, self.n :] = self.vehicle.M
        return M

    def assemble(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Dense ``(M_a, C_a(t), K_a(t), Q_a(t))`` at time ``t`` [s] (see module docstring)."""
        n, nv = self.n, self.nv
        N = n + nv
        M = self.mass_matrix()
        C = np.zeros((N, N))
        K = np.zeros((N, N))
        Q = np.zeros(N)
        if n:
            C[:n, :n] = self.bridge.C
            K[:n, :n] = self.bridge.K
        C[n:, n:] = self.vehicle.C
        K[n:, n:] = self.vehicle.K
        x = self.positions(t)
        Phi, dPhi = self.rows(x)
        r, rd = self.road_motion(x)
        for j in range(self.nc):
            kj, cj = self.k[j], self.c[j]
            e = self.S[j]
            phi, dphi = Phi[j], dPhi[j]
            fr = kj * r[j] + cj * rd[j]  # road forcing through the tire
            if n:
                K[:n, :n] += kj * np.outer(phi, phi)
                C[:n, :n] += cj * np.outer(phi, phi)
                K[:n, n:] -= kj * np.outer(phi, e)
                C[:n, n:] -= cj * np.outer(phi, e)
                K[n:, :n] -= kj * np.outer(e, phi)
                C[n:, :n] -= cj * np.outer(e, phi)
                if self.convective:
                    K[:n, :n] += cj * self.v * np.outer(phi, dphi)
                    K[n:, :n] -= cj * self.v * np.outer(e, dphi)
                Q[:n] -= phi * (self.P[j] + fr)
            K[n:, n:] += kj * np.outer(e, e)
            C[n:, n:] += cj * np.outer(e, e)
            Q[n:] += e * fr
        return M, C, K, Q


class ModalSystem:
    """Fast first-order form of the coupled equations in the bridge's modal coordinates.

    State ``z = [eta (n), eta' (n), u (nv), u' (nv)]`` with ``q = V eta``. For a basis whose
    M_b and K_b are diagonal (``sine``, ``eigen``), V is a diagonal scaling and every
    evaluation is O(n nc); otherwise (``cosine``) V is a dense n x n matrix from one
    generalized eigen-decomposition and each contact row costs O(n^2).

    Parameters
    ----------
    model : CoupledModel
    """

    def __init__(self, model: CoupledModel):
        self.model = m = model
        n, nv = m.n, m.nv
        self.n, self.nv = n, nv
        self.N = n + nv
        if n:
            modes = m.bridge.modes
            self.vdiag, self.V = modes.vdiag, modes.V
            self.omega2 = modes.omega2
            self.two_zeta_omega = modes.two_zeta_omega
            self.basis = m.bridge.basis
        else:
            self.vdiag, self.V = np.ones(0), np.zeros((0, 0))
            self.omega2 = self.two_zeta_omega = np.zeros(0)
            self.basis = None
        if nv:
            Minv = np.linalg.inv(m.vehicle.M)
            self.Minv = Minv
            # u'' = Av [u; u'] + M_v^-1 S^T F_dyn
            self.Av = np.hstack([-Minv @ m.vehicle.K, -Minv @ m.vehicle.C])
            self.MinvST = Minv @ m.S.T
            # tire part of F_dyn from the vehicle side (the tyre law): -Hz [u; u']
            self.Hv = -m.tyres.Hz
        else:
            self.Minv = self.Av = np.zeros((0, 0))
            self.MinvST = np.zeros((0, m.nc))
            self.Hv = np.zeros((m.nc, 0))

    # -- coordinates ---------------------------------------------------------------------
    def to_modal(self, q) -> np.ndarray:
        """eta from bridge basis coordinates q (last axis n)."""
        q = np.asarray(q, dtype=float)
        if self.vdiag is not None:
            return q / self.vdiag
        # V^T M_b V = I  =>  eta = V^T M_b q
        return q @ (self.model.bridge.M @ self.V)

    def from_modal(self, eta) -> np.ndarray:
        """Bridge basis coordinates q = V eta (last axis n)."""
        eta = np.asarray(eta, dtype=float)
        if self.vdiag is not None:
            return eta * self.vdiag
        return eta @ self.V.T

    def state(self, q, qd, u, ud) -> np.ndarray:
        """First-order state z from basis coordinates and vehicle DOFs."""
        return np.concatenate([self.to_modal(q), self.to_modal(qd), np.asarray(u, float),
                               np.asarray(ud, float)])

    def split(self, z):
        """``(q, qd, u, ud)`` in basis coordinates from states z (last axis 2N)."""
        z = np.asarray(z, dtype=float)
        n, nv = self.n, self.nv
        return (self.from_modal(z[..., :n]), self.from_modal(z[..., n:2 * n]),
                z[..., 2 * n:2 * n + nv], z[..., 2 * n + nv:])

    def atol_vector(self, atol: float) -> np.ndarray:
        """Per-state absolute tolerance such that ``atol`` holds in *physical* units: an
        error of ``atol_i`` in eta_i moves no basis coordinate q_j (and so no deflection
        per unit basis function) by more than ``atol`` [m, m/s]; vehicle DOFs get ``atol``.
        """
        a = np.full(2 * self.N, float(atol))
        if self.n:
            scale = self.vdiag if self.vdiag is not None else np.abs(self.V).max(axis=0)
            a[: self.n] = atol / scale
            a[self.n : 2 * self.n] = atol / scale
        return a

    def impulse_jump(self, contact: int, I0: float) -> np.ndarray:
        """State jump dz of an impulse ``I0`` [N s] at ``contact``: dq_a' = M_a^-1 Q."""
        dz = np.zeros(2 * self.N)
        if self.nv:
            dz[2 * self.n + self.nv:] = self.Minv @ (self.model.S[contact] * float(I0))
        return dz

    # -- right-hand side ----------------------------------------------------------------
    def rhs_factory(self, on_span):
        """The right-hand side ``f(t, z)`` for a stretch of time in which the set of contacts
        on the span does not change (the solver restarts where it does).

        Parameters
        ----------
        on_span : array of bool, shape (nc,)
            Which contacts are on the span throughout the stretch.
        """
        m = self.model
        n, nv = self.n, self.nv
        n2 = 2 * n
        nc = m.nc
        on_mask = np.asarray(on_span, bool) if n else np.zeros(nc, bool)
        on = np.flatnonzero(on_mask)
        all_on = on.size == nc
        kin = m.kinematics
        kin_on = kin.subset(on)
        v = m.v
        k, c = m.k, m.c
        kon, con = k[on], c[on]
        Pon = m.P[on]
        road = m.road
        conv = m.convective and on.size > 0
        w2 = self.omega2
        tzw = self.two_zeta_omega if np.any(self.two_zeta_omega) else None
        Av, MinvST, Hv = self.Av, self.MinvST, self.Hv
        vdiag, V = self.vdiag, self.V
        basis = self.basis
        zeros_nc = np.zeros(nc)

        def psi_rows(t):
            phi = basis.rows(kin_on.positions(t))
            return phi * vdiag if vdiag is not None else phi @ V

        def dpsi_rows(t):
            _, dphi, _ = basis._eval(kin_on.positions(t))
            return dphi * vdiag if vdiag is not None else dphi @ V

        def f(t, z):
            out = np.empty_like(z)
            eta, etad, zv = z[:n], z[n:n2], z[n2:]
            # dynamic contact force F_dyn = -k (u_d - g) - c (u_d' - g')
            if nv:
                Fdyn = -(Hv @ zv)
            else:
                Fdyn = zeros_nc.copy()
            if road is not None:
                r, rd = road.motion(kin.positions(t), v)
                Fdyn += k * r + c * rd
            if on.size:
                psi = psi_rows(t)
                fb = kon * (psi @ eta) + con * (psi @ etad)
                if conv:
                    fb += con * v * (dpsi_rows(t) @ eta)
                if all_on:
                    Fdyn += fb
                    Ftot = Pon + Fdyn
                else:
                    Fdyn[on] += fb
                    Ftot = Pon + Fdyn[on]
            out[:n] = etad
            if n:
                acc = -w2 * eta
                if tzw is not None:
                    acc -= tzw * etad
                if on.size:
                    acc -= Ftot @ psi
                out[n:n2] = acc
            if nv:
                out[n2:n2 + nv] = zv[nv:]
                out[n2 + nv:] = Av @ zv + MinvST @ Fdyn
            return out

        return f

    def jacobian_factory(self, on_span):
        """The Jacobian ``J(t) = df/dz`` (dense, 2N x 2N) of :meth:`rhs_factory` for the same
        stretch; the system is linear, so J does not depend on z. For implicit methods."""
        m = self.model
        n, nv = self.n, self.nv
        n2, N2 = 2 * n, 2 * self.N
        on = np.flatnonzero(np.asarray(on_span, bool)) if n else np.zeros(0, int)
        kin_on = m.kinematics.subset(on)
        v = m.v
        kon, con = m.k[on], m.c[on]
        conv = m.convective and on.size > 0
        Hv_on = self.Hv[on]
        MST_on = self.MinvST[:, on]
        vdiag, V, basis = self.vdiag, self.V, self.basis

        def rows(t):
            phi, dphi, _ = basis._eval(kin_on.positions(t))
            if vdiag is not None:
                return phi * vdiag, dphi * vdiag
            return phi @ V, dphi @ V

        def jac(t, z=None):
            J = np.zeros((N2, N2))
            if n:
                J[:n, n:n2] = np.eye(n)
                J[n:n2, :n] = -np.diag(self.omega2)
                J[n:n2, n:n2] = -np.diag(self.two_zeta_omega)
            if nv:
                J[n2:n2 + nv, n2 + nv:] = np.eye(nv)
                J[n2 + nv:, n2:] = self.Av - self.MinvST @ self.Hv
            if on.size:
                psi, dpsi = rows(t)
                dF_deta = kon[:, None] * psi  # d F_dyn[on] / d eta
                if conv:
                    dF_deta = dF_deta + (con * v)[:, None] * dpsi
                dF_detad = con[:, None] * psi
                J[n:n2, :n] -= psi.T @ dF_deta
                J[n:n2, n:n2] -= psi.T @ dF_detad
                if nv:
                    J[n:n2, n2:] += psi.T @ Hv_on
                    J[n2 + nv:, :n] += MST_on @ dF_deta
                    J[n2 + nv:, n:n2] += MST_on @ dF_detad
            return J

        return jac

