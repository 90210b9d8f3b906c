"""Generic FMU adapter for any :class:`vbfmu.physics.vehicle.LinearVehicle`.

A concrete vehicle FMU is a few lines: subclass :class:`LinearVehicleSlave`, set
``vehicle_type`` and implement ``make_vehicle(p)`` (parameters by config key name ->
LinearVehicle), as ``vbfmu_vehicle_rigid_2dof.py`` does. Parameter names, start values,
units and bounds come from the build (``vbfmu_structure.json``, derived from the
experiment schema), so they are defined once.

Inside a step the vehicle is linear time-invariant::

    M u'' + (C + S^T c S) u' + (K + S^T k S) u = S^T (k w(tau) + c wd(tau))

with every ground input reconstructed as ``value + rate tau + rate2 tau^2 / 2``; the step
is the exact matrix-exponential discretization for such inputs (see
``vbfmu.physics.integrators``). An impulse input ``impulse_j`` [N s] that is set to a new
non-zero value is applied once, at the start of the next step, as the velocity jump
``du'/dt += M^-1 e_dj impulse_j``.
"""

from __future__ import annotations

import numpy as np

from models.vbfmu_slave import VbfmuSlave
from vbfmu.physics.integrators import lti_state_matrices, poly_input_propagator

_SIGN = ("displacements upward positive, vehicle DOFs from static equilibrium; "
         "F_j is the force of the vehicle on the ground, positive in compression")


class LinearVehicleSlave(VbfmuSlave):
    """FMU of a linear vehicle on the vbfmu contact interface (see module docstring).

    Variables (contact index j = 1..nc)

    * parameters: the vehicle's config keys, ``speed`` [m/s], ``x_ref0`` [m],
      ``gravity`` (Boolean), ``<dof>_0``, ``<dof>_dot_0``;
    * inputs: ``w_j``, ``wd_j`` [m, m/s] ground displacement and velocity under contact j,
      their rates ``der_w_j``, ``der_wd_j`` and second rates ``der2_w_j``, ``der2_wd_j``,
      ``impulse_j`` [N s];
    * outputs: ``x_j``, ``v_j``, ``F_j``, ``der_F_j``, ``<dof>``, ``<dof>_dot``.
    """

    vehicle_type = ""
    state_attrs = ("_z", "_imp_seen")

    @staticmethod
    def make_vehicle(p: dict):
        """Build the LinearVehicle from the parameter values ``p`` (config key -> value)."""
        raise NotImplementedError

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        s = self.structure
        st = s.get("start", {})
        self._specs = list(s["params"])
        self.dofs = list(s["dofs"])
        self.contacts = list(s["contacts"])
        self.offsets = np.asarray(s["offsets"], dtype=float)
        dof_units = s.get("dof_units", {})
        nv, nc = len(self.dofs), len(self.contacts)
        self.nv, self.nc = nv, nc
        for spec in self._specs:
            self._param(spec["name"], spec["start"], spec.get("description", ""),
                        spec.get("unit"))
        self._param("speed", st.get("speed", 0.0), "vehicle speed v, towards +x [m/s]", "m/s")
        self._param("x_ref0", st.get("x_ref0", 0.0),
                    "position of the vehicle reference point at t = 0 [m]; contact j is at "
                    "x_ref0 + offset_j + v t", "m")
        self._param("gravity", st.get("gravity", False),
                    "add the static weight share of each contact to F_j", boolean=True)
        for d in self.dofs:
            un = dof_units.get(d, "m")
            rate = "rad/s" if un == "rad" else "m/s"
            self._param(f"{d}_0", st.get(f"{d}_0", 0.0), f"initial {d} [{un}]", un)
            self._param(f"{d}_dot_0", st.get(f"{d}_dot_0", 0.0), f"initial {d}_dot [{rate}]",
                        rate)
        names = [c for c in self.contacts]
        groups = (
            ("w", "ground displacement under contact {j} ({c}), upward positive [m]", "m"),
            ("wd", "ground velocity under contact {j} ({c}), upward positive [m/s]", "m/s"),
            ("der_w", "rate of w_{j} inside the step [m/s]", "m/s"),
            ("der_wd", "rate of wd_{j} inside the step [m/s2]", "m/s2"),
            ("der2_w", "second rate of w_{j} inside the step [m/s2]", "m/s2"),
            ("der2_wd", "second rate of wd_{j} inside the step [m/s3]", "m/s3"),
            ("impulse", "impulse on the vehicle at contact {j} ({c}), upward positive, "
                        "applied once at the start of the next step when set to a new "
                        "non-zero value [N s]", "N.s"),
        )
        for prefix, desc, unit in groups:
            for j, c in enumerate(names, start=1):
                self._input(f"{prefix}_{j}", desc.format(j=j, c=c), unit)
        w_all = [f"w_{j}" for j in range(1, nc + 1)] + [f"wd_{j}" for j in range(1, nc + 1)]
        for j, c in enumerate(names, start=1):
            self._output(f"x_{j}", f"position of contact {j} ({c}) along the bridge [m]", "m")
        for j, c in enumerate(names, start=1):
            self._output(f"v_{j}", f"speed of contact {j} ({c}) [m/s]", "m/s")
        for j, c in enumerate(names, start=1):
            self._output(f"F_{j}", f"contact force of contact {j} ({c}) on the ground; "
                         f"{_SIGN} [N]", "N", depends_on=(f"w_{j}", f"wd_{j}"))
        for j in range(1, nc + 1):
            self._output(f"der_F_{j}", f"time derivative of F_{j} [N/s]", "N/s",
                         depends_on=w_all + [f"der_w_{j}", f"der_wd_{j}"])
        for d in self.dofs:
            un = dof_units.get(d, "m")
            self._output(d, f"vehicle DOF {d}, from static equilibrium [{un}]", un)
        for d in self.dofs:
            un = dof_units.get(d, "m")
            rate = "rad/s" if un == "rad" else "m/s"
            self._output(f"{d}_dot", f"velocity of {d} [{rate}]", rate)
        self._z = np.zeros(2 * nv)
        self._imp_seen = np.zeros(nc)
        self._props: dict = {}

    # -- physics ------------------------------------------------------------------------
    def _check_bounds(self):
        for spec in self._specs:
            name, v = spec["name"], self._p[spec["name"]]
            what = spec.get("description", "")
            for key, ok, op in (("gt", lambda v, b: v > b, ">"),
                                ("ge", lambda v, b: v >= b, ">="),
                                ("lt", lambda v, b: v < b, "<"),
                                ("le", lambda v, b: v <= b, "<=")):
                if key in spec and not ok(v, spec[key]):
                    raise ValueError(f"parameter {name} = {v:g} must be {op} {spec[key]:g} "
                                     f"({what})")
        if not self._p["speed"] >= 0:
            raise ValueError(f"parameter speed = {self._p['speed']:g} must be >= 0 m/s")

    def _setup(self):
        self._check_bounds()
        veh = self.make_vehicle({s["name"]: self._p[s["name"]] for s in self._specs})
        if list(veh.dofs) != self.dofs or veh.nc != self.nc:
            raise ValueError(f"vehicle {self.vehicle_type} built DOFs {veh.dofs} and "
                             f"{veh.nc} contacts; this FMU was built for {self.dofs} and "
                             f"{self.nc} contacts")
        self.offsets = veh.offsets
        M, Ct, Kt = veh.rigid_ground_matrices()
        self._A, self._Minv = lti_state_matrices(M, Ct, Kt)
        self._Ct, self._Kt = Ct, Kt
        S = veh.contact_selector()
        self._S = S
        self._k, self._c = veh.k_tire, veh.c_tire
        nv = self.nv
        B = np.zeros((2 * nv, 2 * self.nc))
        B[nv:, :self.nc] = self._Minv @ S.T @ np.diag(self._k)
        B[nv:, self.nc:] = self._Minv @ S.T @ np.diag(self._c)
        self._B = B
        self._jump = self._Minv @ S.T      # velocity jump per unit impulse
        self._pre = veh.preloads()
        self._wts = veh.static_weights()
        self._props = {}
        self._output_map(veh)

    def _output_map(self, veh):
        """The outputs F, der_F, u, u' are affine in y = [u; u'; w; wd; der_w; der_wd]:
        ``out = Y @ y + y0``, one matrix-vector product per evaluation::

            F     = preload + [gravity] weight - k (S u - w) - c (S u' - wd)
            u''   = M^-1 (-Kt u - Ct u' + S^T (k w + c wd))
            der_F = -k (S u' - der_w) - c (S u'' - der_wd)
        """
        nv, nc = self.nv, self.nc
        S, Minv = self._S, self._Minv
        K, C = np.diag(self._k), np.diag(self._c)
        Z = np.zeros((nc, nc))
        F = np.hstack([-K @ S, -C @ S, K, C, Z, Z])
        U = np.hstack([-Minv @ self._Kt, -Minv @ self._Ct, Minv @ S.T @ K, Minv @ S.T @ C,
                       np.zeros((nv, 2 * nc))])
        dF = -C @ S @ U
        dF[:, nv:2 * nv] -= K @ S
        dF[:, 2 * nv + 2 * nc:2 * nv + 3 * nc] += K
        dF[:, 2 * nv + 3 * nc:] += C
        eye = np.eye(2 * nv, 2 * nv + 4 * nc)
        self._Y = np.vstack([F, dF, eye])
        y0 = np.zeros(self._Y.shape[0])
        y0[:nc] = self._pre + (self._wts if self._p["gravity"] else 0.0)
        self._y0 = y0
        self._out_names = ([f"F_{j}" for j in range(1, nc + 1)]
                           + [f"der_F_{j}" for j in range(1, nc + 1)]
                           + list(self.dofs) + [f"{d}_dot" for d in self.dofs])
        self._xv_names = ([f"x_{j}" for j in range(1, nc + 1)]
                          + [f"v_{j}" for j in range(1, nc + 1)])

    def _init_state(self):
        nv = self.nv
        self._z = np.zeros(2 * nv)
        for i, d in enumerate(self.dofs):
            self._z[i] = self._p[f"{d}_0"]
            self._z[nv + i] = self._p[f"{d}_dot_0"]
        self._imp_seen = np.zeros(self.nc)

    def propagator(self, h: float):
        """``(Phi, G)`` of one step ``h``: ``z(h) = Phi z + G [p0; p1; p2]`` (cached).

        ``p0 = [w; wd]``, ``p1 = [der_w; der_wd]``, ``p2 = [der2_w; der2_wd]``.
        """
        P = self._props.get(h)
        if P is None:
            Phi, G = poly_input_propagator(self._A, self._B, h, order=2)
            nc = self.nc
            # inputs continue along their polynomials: [w, wd, dw, dwd] <- Adv [p0; p1; p2]
            Adv = np.zeros((4 * nc, 6 * nc))
            E = np.eye(2 * nc)
            Adv[:2 * nc] = np.hstack([E, h * E, 0.5 * h * h * E])
            Adv[2 * nc:] = np.hstack([0 * E, E, h * E])
            P = (Phi, np.hstack(G), np.hstack([Phi, *G]), Adv)
            if len(self._props) >= 256:  # step sizes t_k+1 - t_k differ in the last bits
                del self._props[next(iter(self._props))]
            self._props[h] = P
        return P[0], P[1]

    def _step(self, h: float):
        nc, nv = self.nc, self.nv
        imp = self._in[6 * nc:7 * nc]
        z = self._z
        if (imp != self._imp_seen).any():
            new = (imp != self._imp_seen) & (imp != 0.0)
            z = z.copy()
            z[nv:] += self._jump @ np.where(new, imp, 0.0)
            self._imp_seen = imp.copy()
        P = self._props.get(h)
        if P is None:
            self.propagator(h)
            P = self._props[h]
        _, _, PG, Adv = P
        p = self._in[:6 * nc]
        self._z = PG @ np.concatenate((z, p))
        # inputs not set again continue along their polynomial
        self._in[:4 * nc] = Adv @ p

    def _compute_outputs(self):
        nc = self.nc
        vals = self._Y @ np.concatenate((self._z, self._in[:4 * nc])) + self._y0
        out = self._out
        out.update(zip(self._out_names, vals.tolist(), strict=True))
        p = self._p
        speed, x0 = p["speed"], p["x_ref0"]
        st = speed * self._t
        x = [x0 + o + st for o in self.offsets.tolist()]
        out.update(zip(self._xv_names, x + [speed] * nc, strict=True))
