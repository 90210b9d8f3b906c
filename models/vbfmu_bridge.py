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

    def _init_state(self):
        self._eta = np.zeros((self.n, 2))

    def propagator(self, hs: float):
        """Per-mode map of a substep ``hs``: ``(Phi, W)`` with
        ``eta(hs) = Phi eta + sum_k W[k] Q(tau_k)`` for the modal force sampled at
        ``tau_k = 0, hs/2, hs`` (exact for a force quadratic over the substep; cached)."""
        P = self._props.get(hs)
        if P is None:
            Phi, G = poly_input_propagator(self._A, self._B, hs, order=2)
            G = [g[:, :, 0] for g in G]                    # (n, 2) each
            # rates of the quadratic through the three samples (see quadratic_rates)
            T = np.array([[1.0, 0.0, 0.0],
                          [-3.0 / hs, 4.0 / hs, -1.0 / hs],
                          [4.0 / hs**2, -8.0 / hs**2, 4.0 / hs**2]])
            W = np.einsum("ik,ins->kns", T, np.array(G))   # (3, n, 2)
            P = (Phi, W)
            if len(self._props) >= max(16, 2**22 // (8 * self.n)):  # oldest out, <= 42 MB
                del self._props[next(iter(self._props))]
            self._props[hs] = P
        return P

    def _pieces(self, x, v, h):
        """Substeps ``(start, length)`` of a step ``h``: split where a contact enters or
        leaves the span, then short enough for :data:`SUBSTEP_PHASE`."""
        L = self._p["L"]
        cuts = [0.0, h]
        for xj, vj in zip(x.tolist(), v.tolist(), strict=True):
            if vj != 0.0:
                for xe in (0.0, L):
                    tc = (xe - xj) / vj
                    if 1e-12 * h < tc < h * (1.0 - 1e-12):
                        cuts.append(tc)
        cuts.sort()
        vmax = float(np.max(np.abs(v))) if len(v) else 0.0
        hs_max = SUBSTEP_PHASE / (self._kappa * vmax) if vmax > 0 else math.inf
        out = []
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            m = max(1, math.ceil((b - a) / hs_max))
            hs = (b - a) / m
            out.extend((a + i * hs, hs) for i in range(m))
        return out

    def _step(self, h: float):
        nc = self.nc
        x, v, F, dF, d2F = (self._in[i * nc:(i + 1) * nc].copy() for i in range(5))
        L = self._p["L"]
        eta = self._eta
        V, basis = self._V, self._basis
        for a, hs in self._pieces(x, v, h):
            tau = np.array([a, a + 0.5 * hs, a + hs])[:, None]            # (3, 1)
            mask = on_span(x + v * (a + 0.5 * hs), L)                      # whole substep
            xs = x + v * tau                                               # (3, nc)
            Fs = np.where(mask, F + dF * tau + 0.5 * d2F * tau * tau, 0.0)
            # phi is 0 at both supports, so the samples need no mask of their own
            PV = (basis.phi(xs.ravel()) @ V).reshape(3, nc, -1)            # (3, nc, n)
            Q = -np.einsum("kcn,kc->kn", PV, Fs)                           # modal force
            Phi, W = self.propagator(hs)
            eta = np.einsum("nij,nj->ni", Phi, eta) + np.einsum("kns,kn->ns", W, Q)
        self._eta = eta
        # inputs not set again continue along their polynomial
        self._in[:nc] = x + v * h
        self._in[2 * nc:3 * nc] = F + dF * h + 0.5 * d2F * h * h
        self._in[3 * nc:4 * nc] = dF + d2F * h

    def _compute_outputs(self):
        nc, L = self.nc, self._p["L"]
        x, v, F = self._in[:nc], self._in[nc:2 * nc], self._in[2 * nc:3 * nc]
        V, eta = self._V, self._eta
        mask = on_span(x, L)[:, None]
        phi, dphi, d2phi = (np.where(mask, r, 0.0) for r in self._basis.eval_all(x))
        etadd = -(phi @ V).T @ F - self._cm * eta[:, 1] - self._w2 * eta[:, 0]
        Y = V @ np.column_stack((eta, etadd))              # columns q, qd, qdd
        R = phi @ Y                                        # w, dw/dt, phi qdd
        D = dphi @ Y[:, :2]                                # slope, d(slope)/dt
        w, dw_dt, acc = R[:, 0], R[:, 1], R[:, 2]
        der_w = dw_dt + v * D[:, 0]
        if self._p["convective"]:
            wd = der_w
            der_wd = acc + 2.0 * v * D[:, 1] + v * v * (d2phi @ Y[:, 0])
        else:
            wd = dw_dt
            der_wd = acc + v * D[:, 1]
        out = self._out
        for j, (a, b, c, d) in enumerate(zip(w.tolist(), wd.tolist(), der_w.tolist(),
                                             der_wd.tolist(), strict=True), start=1):
            out[f"w_{j}"], out[f"wd_{j}"], out[f"der_w_{j}"], out[f"der_wd_{j}"] = a, b, c, d
        out["w_mid"] = float(self._phi_mid @ Y[:, 0])
        for i, (qi, qdi) in enumerate(Y[:, :2].tolist(), start=1):
            out[f"q{i}"], out[f"qd{i}"] = qi, qdi
