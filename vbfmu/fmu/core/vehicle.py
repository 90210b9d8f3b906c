"""The FMU of any linear vehicle on the vbfmu contact interface.

One model for every vehicle type of the registry: the type, its DOFs, contacts and
parameters (names, units, bounds) come from the structure; ``make_vehicle(values)`` turns
parameter values into the :class:`~vbfmu.physics.vehicle.LinearVehicle` (in a pythonfmu FMU
the code generated from the type's definition, in process the registry entry itself).
The step and the outputs are :class:`~vbfmu.physics.vehicle_step.VehicleStepper`.

Variables (contact index j = 1..nc)

* parameters: the type's parameters, ``speed`` [m/s], ``x_ref0`` [m], ``gravity``
  (Boolean), ``<dof>_0``, ``<dof>_dot_0``;
* inputs: ``w_j``, ``wd_j`` [m, m/s] ground displacement and velocity under contact j,
  their rates ``der_w_j``, ``der_wd_j`` and second rates ``der2_w_j``, ``der2_wd_j``, and
  ``impulse_j`` [N s]: applied once, at once, when set to a new non-zero value after
  initialization (the velocities jump; the outputs read next already show it);
* outputs: ``x_j``, ``v_j``, ``F_j`` (depends on ``w_j``, ``wd_j``), ``der_F_j`` (on every
  ``w``, ``wd`` and ``der_w_j``, ``der_wd_j``), ``<dof>``, ``<dof>_dot``; ``F_j``,
  ``der_F_j`` and ``<dof>_dot`` also depend on every ``impulse_k`` (setting it changes
  them at once).
"""

from __future__ import annotations

import numpy as np

from ...physics.params import Param
from ...physics.vehicle_step import VehicleStepper
from .base import FmuModel, Variable, parameter

_SIGN = ("displacements upward positive, vehicle DOFs from static equilibrium; "
         "F_j is the force of the vehicle on the ground, positive in compression")

#: parameters every vehicle FMU has besides its type's
SPEED = Param("speed", "m/s", "vehicle speed v, towards +x", ge=0)
X_REF0 = Param("x_ref0", "m", "position of the vehicle reference point at t = 0; contact j "
               "is at x_ref0 + offset_j + v t")


class VehicleModel(FmuModel):
    """A linear vehicle as an FMU (see the module docstring).

    Parameters
    ----------
    structure : dict
        ``vehicle_type``, ``dofs``, ``contacts`` (names), ``dof_units``, ``params``
        (:meth:`Param.spec` of each), ``start`` (start values by variable name).
    make_vehicle : callable
        Parameter values (by name) -> LinearVehicle.
    """

    kind = "vehicle"
    state_attrs = ("_z", "_imp_seen")
    feedthrough = True

    def __init__(self, structure: dict, make_vehicle):
        self.make_vehicle = make_vehicle
        self.dofs = list(structure["dofs"])
        self.contacts = list(structure["contacts"])
        self.nv, self.nc = len(self.dofs), len(self.contacts)
        self.type_params = [Param.from_spec(s) for s in structure["params"]]
        super().__init__(structure)
        self._z = np.zeros(2 * self.nv)
        self._imp_seen = np.zeros(self.nc)
        self._imp_slice = slice(6 * self.nc, 7 * self.nc)
        self._stepper = None

    def declare(self, structure):
        st = structure.get("start", {})
        units = structure.get("dof_units", {})
        for p in self.type_params:
            yield parameter(p, st.get(p.name))
        yield parameter(SPEED, st.get("speed", 0.0))
        yield parameter(X_REF0, st.get("x_ref0", 0.0))
        yield Variable("gravity", "parameter", "Boolean", bool(st.get("gravity", False)),
                       description="add the static weight share of each contact to F_j")
        for d in self.dofs:
            un = units.get(d, "m")
            rate = "rad/s" if un == "rad" else "m/s"
            yield Variable(f"{d}_0", "parameter", start=float(st.get(f"{d}_0", 0.0)),
                           unit=un, description=f"initial {d} [{un}]")
            yield Variable(f"{d}_dot_0", "parameter", start=float(st.get(f"{d}_dot_0", 0.0)),
                           unit=rate, description=f"initial {d}_dot [{rate}]")
        nc, names = self.nc, self.contacts
        groups = (
            ("w", "ground displacement under contact {j} ({c}), upward positive [m]", "m",
             None),
            ("wd", "ground velocity under contact {j} ({c}), upward positive [m/s]", "m/s",
             None),
            ("der_w", "rate of w_{j} inside the step [m/s]", "m/s", ("w", 1)),
            ("der_wd", "rate of wd_{j} inside the step [m/s2]", "m/s2", ("wd", 1)),
            ("der2_w", "second rate of w_{j} inside the step [m/s2]", "m/s2", ("w", 2)),
            ("der2_wd", "second rate of wd_{j} inside the step [m/s3]", "m/s3", ("wd", 2)),
            ("impulse", "impulse on the vehicle at contact {j} ({c}), upward positive, "
                        "applied once, at once, when set to a new non-zero value after "
                        "initialization [N s]", "N.s", None),
        )
        for prefix, desc, unit, of in groups:
            for j, c in enumerate(names, start=1):
                yield Variable(f"{prefix}_{j}", "input", start=0.0, unit=unit,
                               description=desc.format(j=j, c=c),
                               derivative_of=(f"{of[0]}_{j}", of[1]) if of else None)
        w_all = tuple(f"w_{j}" for j in range(1, nc + 1)) + tuple(
            f"wd_{j}" for j in range(1, nc + 1))
        # setting impulse_k makes the velocities jump at once: F, der_F and the DOF
        # velocities change without time advancing (a master must set the impulse before
        # it reads them)
        kicks = tuple(f"impulse_{k}" for k in range(1, nc + 1))
        for j, c in enumerate(names, start=1):
            yield Variable(f"x_{j}", "output", unit="m",
                           description=f"position of contact {j} ({c}) along the bridge [m]")
        for j, c in enumerate(names, start=1):
            yield Variable(f"v_{j}", "output", unit="m/s",
                           description=f"speed of contact {j} ({c}) [m/s]")
        for j, c in enumerate(names, start=1):
            yield Variable(f"F_{j}", "output", unit="N",
                           description=f"contact force of contact {j} ({c}) on the ground; "
                                       f"{_SIGN} [N]",
                           depends_on=(f"w_{j}", f"wd_{j}") + kicks)
        for j in range(1, nc + 1):
            yield Variable(f"der_F_{j}", "output", unit="N/s",
                           description=f"time derivative of F_{j} [N/s]",
                           depends_on=w_all + (f"der_w_{j}", f"der_wd_{j}") + kicks)
        for d in self.dofs:
            un = units.get(d, "m")
            yield Variable(d, "output", unit=un,
                           description=f"vehicle DOF {d}, from static equilibrium [{un}]")
        for d in self.dofs:
            rate = "rad/s" if units.get(d, "m") == "rad" else "m/s"
            yield Variable(f"{d}_dot", "output", unit=rate,
                           description=f"velocity of {d} [{rate}]", depends_on=kicks)

    # -- physics ---------------------------------------------------------------------------
    def _setup(self):
        p = self.p
        veh = self.make_vehicle({q.name: p[q.name] for q in self.type_params})
        if list(veh.dofs) != self.dofs or veh.nc != self.nc:
            raise ValueError(f"vehicle {veh.name} built DOFs {veh.dofs} and {veh.nc} "
                             f"contacts; this FMU was built for {self.dofs} and {self.nc}")
        self._stepper = VehicleStepper(veh, bool(p["gravity"]), p["speed"], p["x_ref0"])

    def _init_state(self):
        nv = self.nv
        z = np.zeros(2 * nv)
        for i, d in enumerate(self.dofs):
            z[i] = self.p[f"{d}_0"]
            z[nv + i] = self.p[f"{d}_dot_0"]
        self._z = z
        self._imp_seen = self.u[6 * self.nc:7 * self.nc].copy()  # set before: not applied

    def set_inputs(self, idx, values):
        super().set_inputs(idx, values)
        if not self.initialized or int(np.max(idx)) < self._imp_slice.start:
            return
        imp = self.u[self._imp_slice]
        seen = self._imp_seen
        if (imp != seen).any():  # an impulse set to a new non-zero value acts at once
            new = (imp != seen) & (imp != 0.0)
            if new.any():
                self._z = self._stepper.kick(self._z, np.where(new, imp, 0.0))
            self._imp_seen = imp.copy()
            self.dirty = True

    def _step(self, h: float):
        nc = self.nc
        z, adv = self._stepper.step(self._z, self.u[:6 * nc], h)
        self._z = z
        self.u[:4 * nc] = adv  # inputs not set again continue along their polynomial

    def _compute(self):
        st = self._stepper
        x = st.kinematics.positions(self.t)
        vals = st.outputs(self._z, self.u)
        nc = self.nc
        return np.concatenate((x, np.full(nc, st.kinematics.speed), vals))
