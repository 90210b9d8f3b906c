"""FMU of the Euler-Bernoulli bridge (assumed modes) under moving contact forces.

Structure (fixed by the build, from ``vbfmu_structure.json``): number of terms ``n``,
``support``, ``basis``, number of contacts ``nc``. Parameters: ``L``, ``rho``, ``EI``,
``zeta``, ``convective``.

Inside a step the bridge is linear time-invariant; the contacts enter only through the
generalized force ``Q(tau) = -sum_j phi(x_j(tau))^T F_j(tau)`` with
``x_j(tau) = x_j + v_j tau`` and ``F_j(tau) = F_j + der_F_j tau + der2_F_j tau^2 / 2``.
In the mass-normalized modes of the bridge (``q = V eta``; modal damping keeps them
uncoupled) each mode is stepped exactly (matrix exponential) for a forcing that is
quadratic over a substep; the substeps interpolate the modal force at their ends and
middle. Substeps are split where a contact enters or leaves the span and are short enough
that the fastest basis wave moves less than :data:`SUBSTEP_PHASE` rad under a contact, so
the FMU's error stays far below the coupling error of the co-simulation.

No output depends directly on an input: the outputs are computed at the end of each step
from the state and the inputs extrapolated to that time.
"""

from __future__ import annotations

import math

import numpy as np

from models.vbfmu_slave import VbfmuSlave
from vbfmu.physics.bridge import Bridge, BridgeParams, generalized_eigh
from vbfmu.physics.contact import on_span
from vbfmu.physics.integrators import poly_input_propagator

#: largest phase [rad] the fastest basis function moves under a contact in one substep
SUBSTEP_PHASE = 0.05


class VbfmuBridge(VbfmuSlave):
    """The bridge as an FMI 2.0 co-simulation FMU (see module docstring).

    Variables (contact index j = 1..nc)

    * parameters: ``L`` [m], ``rho`` [kg/m], ``EI`` [N m2], ``zeta`` [-], ``convective``;
    * inputs: ``x_j`` [m], ``v_j`` [m/s], ``F_j`` [N] (compression positive), ``der_F_j``
      [N/s], ``der2_F_j`` [N/s2];
    * outputs: ``w_j``, ``wd_j`` (deflection and its total time derivative under contact j,
      upward positive), ``der_w_j``, ``der_wd_j`` (their rates), ``w_mid`` (deflection at
      L/2), ``q1..qN``, ``qd1..qdN`` (basis coordinates and rates).
    """

    state_attrs = ("_eta",)
    feedthrough = False

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        s = self.structure
        self.n, self.nc = int(s["n"]), int(s["nc"])
        self.support, self.basis_name = s["support"], s["basis"]
        st = s.get("start", {})
        self._param("L", st.get("L", 1.0), "span [m]", "m")
        self._param("rho", st.get("rho", 1.0), "mass per unit length [kg/m]", "kg/m")
        self._param("EI", st.get("EI", 1.0), "bending stiffness [N m2]", "N.m2")
        self._param("zeta", st.get("zeta", 0.0), "modal damping ratio of every mode [-]")
        self._param("convective", st.get("convective", False),
                    "include v dw/dx in the ground velocity wd_j", boolean=True)
        nc, n = self.nc, self.n
        groups = (
            ("x", "position of contact {j} along the bridge [m]", "m"),
            ("v", "speed of contact {j} [m/s]", "m/s"),
            ("F", "force of contact {j} on the bridge, positive in compression (downward) "
                  "[N]", "N"),
            ("der_F", "rate of F_{j} inside the step [N/s]", "N/s"),
            ("der2_F", "second rate of F_{j} inside the step [N/s2]", "N/s2"),
        )
        for prefix, desc, unit in groups:
            for j in range(1, nc + 1):
                self._input(f"{prefix}_{j}", desc.format(j=j), unit)
        outs = (
            ("w", "bridge deflection under contact {j}, upward positive; 0 off the span [m]",
             "m"),
            ("wd", "total time derivative of the deflection under contact {j} (partial "
                   "dw/dt, plus v dw/dx if convective) [m/s]", "m/s"),
            ("der_w", "time derivative of w_{j} [m/s]", "m/s"),
            ("der_wd", "time derivative of wd_{j} [m/s2]", "m/s2"),
        )
        for prefix, desc, unit in outs:
            for j in range(1, nc + 1):
                self._output(f"{prefix}_{j}", desc.format(j=j), unit)
        self._output("w_mid", "deflection at mid-span x = L/2, upward positive [m]", "m")
        for i in range(1, n + 1):
            self._output(f"q{i}", f"basis coordinate q{i} (w = phi(x) q) [m]", "m")
        for i in range(1, n + 1):
            self._output(f"qd{i}", f"rate of q{i} [m/s]", "m/s")
        self._eta = np.zeros((n, 2))
        self._props: dict = {}

    # -- physics ------------------------------------------------------------------------
    def _setup(self):
        p = self._p
        for name, what in (("L", "span [m]"), ("rho", "mass per unit length [kg/m]"),
                           ("EI", "bending stiffness [N m2]")):
            if not p[name] > 0:
                raise ValueError(f"parameter {name} = {p[name]:g} must be > 0 ({what})")
        if not 0.0 <= p["zeta"] < 1.0:
            raise ValueError(f"parameter zeta = {p['zeta']:g} must be in [0, 1) "
                             "(modal damping ratio)")
        br = Bridge(BridgeParams(L=p["L"], rho=p["rho"], EI=p["EI"], n=self.n,
                                 support=self.support, basis=self.basis_name, zeta=p["zeta"]))
        lam, V = generalized_eigh(br.K, br.M)
        if not np.all(lam > 0):
            raise ValueError("bridge stiffness matrix is not positive definite")
        Cm = V.T @ br.C @ V
        self._bridge, self._basis, self._V = br, br.basis, V
        self._w2, self._cm = lam, np.diag(Cm).copy()
        A = np.zeros((self.n, 2, 2))
        A[:, 0, 1] = 1.0
        A[:, 1, 0] = -lam
        A[:, 1, 1] = -self._cm
        B = np.zeros((self.n, 2, 1))
        B[:, 1, 0] = 1.0
        self._A, self._B = A, B
        # fastest spatial wave number of the basis (beam: omega^2 = EI kappa^4 / rho)
        self._kappa = float((lam.max() * p["rho"] / p["EI"]) ** 0.25)
        self._phi_mid = self._basis.phi(p["L"] / 2.0)
        self._props = {}
        # [q; qd; qdd] = Ymap [eta.ravel(); phi^T F],  qdd = V (-cm eta_d - w2 eta) - V V^T phi^T F
        n = self.n
        Ymap = np.zeros((3, n, n, 2))
        Ymap[0, :, :, 0] = V
        Ymap[1, :, :, 1] = V
        Ymap[2, :, :, 0] = -V * lam
        Ymap[2, :, :, 1] = -V * self._cm
        # acting on [eta.ravel(); phi^T F]
        self._Ymap = np.hstack((Ymap.reshape(3 * n, 2 * n),
                                np.vstack((np.zeros((2 * n, n)), -(V @ V.T)))))
        self._samplers, self._advances, self._singles = {}, {}, {}
        self._phi_mid_row = self._phi_mid[None, :]
        nc = self.nc
        self._out_names = ([f"{pre}_{j}" for pre in ("w", "wd", "der_w", "der_wd")
                            for j in range(1, nc + 1)] + ["w_mid"]
                           + [f"q{i}" for i in range(1, n + 1)]
                           + [f"qd{i}" for i in range(1, n + 1)])

    def _init_state(self):
        self._eta = np.zeros((self.n, 2))

    def propagator(self, hs: float):
        """Per-mode map of a substep ``hs``: ``(Phi, W)`` with
        ``eta(hs) = Phi eta + sum_k W[k] Q(tau_k)`` for the modal force sampled at
        ``tau_k = 0, hs/2, hs`` (exact for a force quadratic over the substep; cached)."""
        return self._propagator(hs)[:2]

    def _propagator(self, hs: float):
        """``(Phi, W, P)``: :meth:`propagator` and the same map as one matrix ``P`` of
        shape (2n, 5n) acting on ``[eta.ravel(); r.ravel()]`` with the basis-coordinate
        loads ``r[k] = sum_j phi(x_j(tau_k)) F_j(tau_k)`` (the modal projection
        ``Q = -r V`` folded in; cached per substep length)."""
        P = self._props.get(hs)
        if P is None:
            n = self.n
            Phi, G = poly_input_propagator(self._A, self._B, hs, order=2)
            G = [g[:, :, 0] for g in G]                    # (n, 2) each
            # rates of the quadratic through the three samples (see quadratic_rates)
            T = np.array([[1.0, 0.0, 0.0],
                          [-3.0 / hs, 4.0 / hs, -1.0 / hs],
                          [4.0 / hs**2, -8.0 / hs**2, 4.0 / hs**2]])
            W = np.einsum("ik,ins->kns", T, np.array(G))   # (3, n, 2)
            big = np.zeros((n, 2, 2 * n + 3 * n))
            idx = np.arange(n)
            big[idx, :, 2 * idx] = Phi[:, :, 0]
            big[idx, :, 2 * idx + 1] = Phi[:, :, 1]
            # eta_i,s += sum_k W[k,i,s] Q[k,i],  Q[k,i] = -sum_m r[k,m] V[m,i]
            big[:, :, 2 * n:] = -np.einsum("kis,mi->iskm", W, self._V).reshape(n, 2, 3 * n)
            P = (Phi, W, big.reshape(2 * n, 5 * n))
            if len(self._props) >= max(16, 2**22 // (8 * self.n)):  # oldest out, <= 42 MB
                del self._props[next(iter(self._props))]
            self._props[hs] = P
        return P

    def _pieces(self, x, v, h):
        """Substeps ``(start, length)`` of a step ``h``: split where a contact enters or
        leaves the span, then short enough for :data:`SUBSTEP_PHASE` (``x``, ``v``:
        lists of floats)."""
        L = self._p["L"]
        cuts = [0.0, h]
        lo, hi = 1e-12 * h, h * (1.0 - 1e-12)
        for xj, vj in zip(x, v, strict=True):
            if vj != 0.0:
                for xe in (0.0, L):
                    tc = (xe - xj) / vj
                    if lo < tc < hi:
                        cuts.append(tc)
        vmax = max(abs(vj) for vj in v) if v else 0.0
        hs_max = SUBSTEP_PHASE / (self._kappa * vmax) if vmax > 0 else math.inf
        if len(cuts) == 2 and h <= hs_max:
            return ((0.0, h),)                 # the usual case: one substep
        cuts.sort()
        out = []
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            m = max(1, math.ceil((b - a) / hs_max))
            hs = (b - a) / m
            out.extend((a + i * hs, hs) for i in range(m))
        return out

    def _sampler(self, a: float, hs: float):
        """Matrix ``S`` (6 nc, 5 nc): ``S @ inputs[:5 nc]`` = the contact positions and
        forces ``[x_j(tau_k); F_j(tau_k)]`` at ``tau_k = a + (0, 1/2, 1) hs``, k-major
        (cached for substeps starting at 0)."""
        key = (a, hs)
        S = self._samplers.get(key)
        if S is None:
            nc = self.nc
            E = np.eye(nc)
            blocks = []
            for tau in (a, a + 0.5 * hs, a + hs):      # x + v tau
                blocks.append(np.hstack([E, tau * E, 0 * E, 0 * E, 0 * E]))
            for tau in (a, a + 0.5 * hs, a + hs):      # F + dF tau + d2F tau^2 / 2
                blocks.append(np.hstack([0 * E, 0 * E, E, tau * E, 0.5 * tau * tau * E]))
            S = np.vstack(blocks)
            if a == 0.0:
                if len(self._samplers) >= 64:
                    del self._samplers[next(iter(self._samplers))]
                self._samplers[key] = S
        return S

    def _advance(self, h: float):
        """Matrix (4 nc, 5 nc): inputs not set again continue along their polynomial,
        ``[x + v h; v; F + dF h + d2F h^2 / 2; dF + d2F h]`` (cached)."""
        A = self._advances.get(h)
        if A is None:
            nc = self.nc
            E, Z = np.eye(nc), np.zeros((nc, nc))
            A = np.block([[E, h * E, Z, Z, Z], [Z, E, Z, Z, Z],
                          [Z, Z, E, h * E, 0.5 * h * h * E], [Z, Z, Z, E, h * E]])
            if len(self._advances) >= 256:
                del self._advances[next(iter(self._advances))]
            self._advances[h] = A
        return A

    def _single(self, h: float):
        """``[sampler(0, h); advance(h)]``: samples and advanced inputs of a step done in
        one substep, from one product (cached)."""
        M = self._singles.get(h)
        if M is None:
            M = np.vstack((self._sampler(0.0, h), self._advance(h)))
            if len(self._singles) >= 256:
                del self._singles[next(iter(self._singles))]
            self._singles[h] = M
        return M

    def _step(self, h: float):
        nc, n = self.nc, self.n
        inp = self._in
        u = inp[:5 * nc]
        L = self._p["L"]
        e = self._eta.ravel()
        rows = self._basis.rows
        ul = u.tolist()
        xl, vl = ul[:nc], ul[nc:2 * nc]
        pieces = self._pieces(xl, vl, h)
        one = len(pieces) == 1
        for a, hs in pieces:
            y = (self._single(h) if one else self._sampler(a, hs)) @ u
            xs, Fs = y[:3 * nc], y[3 * nc:6 * nc]
            am = a + 0.5 * hs
            on = [0.0 <= xj + vj * am <= L for xj, vj in zip(xl, vl, strict=True)]
            if not all(on):                                 # masked for the whole substep
                Fs = Fs * np.tile(np.array(on, dtype=float), 3)
            # phi is 0 at both supports, so the samples need no mask of their own
            r = np.matmul(Fs.reshape(3, 1, nc), rows(xs).reshape(3, nc, n))  # (3, 1, n)
            e = self._propagator(hs)[2] @ np.concatenate((e, r.ravel()))
        self._eta = e.reshape(n, 2)
        # inputs not set again continue along their polynomial
        inp[:4 * nc] = y[6 * nc:] if one else self._advance(h) @ u

    def _compute_outputs(self):
        nc, n, L = self.nc, self.n, self._p["L"]
        inp = self._in
        x, F = inp[:nc], inp[2 * nc:3 * nc]
        xl, vl = x.tolist(), inp[nc:2 * nc].tolist()
        phi, dphi, d2phi = self._basis._eval(x)
        if not all(0.0 <= xj <= L for xj in xl):
            mask = on_span(x, L)[:, None]
            phi, dphi, d2phi = (np.where(mask, r, 0.0) for r in (phi, dphi, d2phi))
        # [q; qd; qdd] = V [eta, etadd],  etadd = -V^T phi^T F - cm eta_d - w2 eta
        Y = self._Ymap @ np.concatenate((self._eta.ravel(), F @ phi))
        # rows phi_j, phi'_j, phi''_j, phi(L/2) times the columns q, qd, qdd
        R = (np.concatenate((phi, dphi, d2phi, self._phi_mid_row)) @ Y.reshape(3, n).T).tolist()
        w, wd, der_w, der_wd = [], [], [], []
        conv = self._p["convective"]
        for j in range(nc):
            vj = vl[j]
            wj, dwj, accj = R[j]
            sj, sdj = R[nc + j][:2]
            dw = dwj + vj * sj
            w.append(wj)
            der_w.append(dw)
            if conv:
                wd.append(dw)
                der_wd.append(accj + 2.0 * vj * sdj + vj * vj * R[2 * nc + j][0])
            else:
                wd.append(dwj)
                der_wd.append(accj + vj * sdj)
        vals = w + wd + der_w + der_wd + [R[3 * nc][0]] + Y[:2 * n].tolist()
        self._out.update(zip(self._out_names, vals, strict=True))
