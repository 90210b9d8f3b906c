"""Pure-Python slaves with the FMU variable contract, for testing the master without FMUs.

:class:`FakeVehicle` and :class:`FakeBridge` implement :class:`~vbfmu.cosim.slave.SlaveBase`
with the variable names of docs/ARCHITECTURE.md ("FMU variable contract") and the physics of
:mod:`vbfmu.physics`:

* the vehicle is linear time-invariant, so a step is exact for inputs that are polynomial
  in time inside the step (:func:`vbfmu.physics.integrators.poly_input_propagator`);
* the bridge has moving contacts, so a step is classical RK4 on substeps short against the
  highest bridge frequency and the contact transit time.

They also take faults on request (``fail_at``: doStep returns Discard or Error from that
time on), so fault handling is testable without building a broken FMU.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from ..errors import FmuCallError
from ..physics.coupled import CoupledModel
from ..physics.integrators import poly_input_propagator
from .slave import SlaveBase


class _FakeBase(SlaveBase):
    can_get_set_state = True

    def __init__(self, name: str, fail_at: float | None = None, fail_status: str = "Discard"):
        super().__init__()
        self.name = name
        self.fail_at = fail_at
        self.fail_status = fail_status
        self._t = 0.0
        self._init = False
        self.calls = 0

    def _declare(self, params, inputs, outputs):
        self._params = dict(params)
        self._inputs = {n: 0.0 for n in inputs}
        self._outputs = list(outputs)
        self.variables = {**{n: "parameter" for n in params}, **{n: "input" for n in inputs},
                          **{n: "output" for n in outputs}}
        self._register()

    def setup(self, t_start, start_values, t_stop=None):
        self.require(list(start_values))
        for k, v in start_values.items():
            if self.variables[k] != "parameter":
                raise FmuCallError(self.name, "fmi2SetReal", f"{k} is not a parameter")
            self._params[k] = v
        self._t = float(t_start)
        self._init = True
        self._init_state()

    def exit_initialization(self):
        self._init_state()

    def setReal(self, names, values):
        for n, v in zip(names, values, strict=True):
            if self.variables.get(n) != "input":
                raise FmuCallError(self.name, "fmi2SetReal", f"{n!r} is not an input")
            self._inputs[n] = float(v)
            self._on_input(n, float(v))

    def _on_input(self, name, value):
        pass

    def getReal(self, names):
        out = self._outputs_now()
        vals = []
        for n in names:
            if n in out:
                vals.append(out[n])
            elif n in self._inputs:
                vals.append(self._inputs[n])
            else:
                vals.append(float(self._params[n]))
        return np.array(vals, dtype=float)

    def doStep(self, t, h):
        self.calls += 1
        if self.fail_at is not None and t + h > self.fail_at:
            raise FmuCallError(self.name, "fmi2DoStep",
                               f"status {self.fail_status}; FMU says: injected fault at "
                               f"t = {t:.6g} s")
        vals = np.array(list(self._inputs.values()))
        if not np.all(np.isfinite(vals)):
            raise FmuCallError(self.name, "fmi2DoStep",
                               "status Discard; FMU says: non-finite input")
        if abs(t - self._t) > 1e-9 * max(1.0, abs(t)):
            raise FmuCallError(self.name, "fmi2DoStep",
                               f"status Error; step starts at {t!r}, FMU is at {self._t!r}")
        self._step(float(h))
        self._t = float(t) + float(h)

    def getFMUstate(self):
        return copy.deepcopy(self._state_dict())

    def setFMUstate(self, state):
        for k, v in copy.deepcopy(state).items():
            setattr(self, k, v)

    def _state_dict(self):
        return {k: getattr(self, k) for k in self._state_names}


class FakeVehicle(_FakeBase):
    """A linear vehicle slave (exact LTI step for polynomial inputs).

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
        Vehicle, speed, reference position and gravity come from here.
    name : str
        Instance name.
    fail_at : float, optional
        Time [s] from which doStep fails (fault injection).
    """

    _state_names = ("_t", "_z", "_inputs", "_pending")

    def __init__(self, scenario, name: str = "vehicle", fail_at=None, fail_status="Discard"):
        super().__init__(name, fail_at, fail_status)
        veh = scenario.vehicle
        self.model = CoupledModel(veh, None, scenario.speed, scenario.x_ref0,
                                  scenario.gravity, scenario.convective)
        self.nv, self.nc = veh.nv, veh.nc
        J = range(1, self.nc + 1)
        dofs = veh.dofs
        params = {"speed": scenario.speed, "x_ref0": scenario.x_ref0}
        params.update({f"{d}_0": 0.0 for d in dofs})
        params.update({f"{d}_dot_0": 0.0 for d in dofs})
        inputs = [f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd", "der2_w", "der2_wd",
                                       "impulse") for j in J]
        outputs = ([f"{p}_{j}" for p in ("x", "v", "F", "der_F") for j in J]
                   + list(dofs) + [f"{d}_dot" for d in dofs])
        self._declare(params, inputs, outputs)
        self.dofs = dofs
        M = veh.M
        Mt, Ct, Kt = veh.rigid_ground_matrices()
        nv = self.nv
        self.Minv = np.linalg.inv(M) if nv else np.zeros((0, 0))
        self.A = np.zeros((2 * nv, 2 * nv))
        if nv:
            self.A[:nv, nv:] = np.eye(nv)
            self.A[nv:, :nv] = -self.Minv @ Kt
            self.A[nv:, nv:] = -self.Minv @ Ct
        S = veh.contact_selector()
        self.S = S
        self.B = np.zeros((2 * nv, 2 * self.nc))
        if nv:
            self.B[nv:, :self.nc] = self.Minv @ S.T @ np.diag(veh.k_tire)
            self.B[nv:, self.nc:] = self.Minv @ S.T @ np.diag(veh.c_tire)
        self._cache = {}
        self._pending = np.zeros(self.nc)
        self._z = np.zeros(2 * nv)

    def _init_state(self):
        nv = self.nv
        self._z = np.zeros(2 * nv)
        for i, d in enumerate(self.dofs):
            self._z[i] = self._params[f"{d}_0"]
            self._z[nv + i] = self._params[f"{d}_dot_0"]
        self._pending = np.zeros(self.nc)

    def _on_input(self, name, value):
        if name.startswith("impulse_"):
            self._pending[int(name.split("_")[1]) - 1] = value

    def _vec(self, prefix):
        return np.array([self._inputs[f"{prefix}_{j}"] for j in range(1, self.nc + 1)])

    def _step(self, h):
        nv, nc = self.nv, self.nc
        if nv and np.any(self._pending):
            self._z[nv:] += self.Minv @ (self.S.T @ self._pending)
        self._pending = np.zeros(nc)
        p0 = np.concatenate([self._vec("w"), self._vec("wd")])
        p1 = np.concatenate([self._vec("der_w"), self._vec("der_wd")])
        p2 = np.concatenate([self._vec("der2_w"), self._vec("der2_wd")])
        if nv:
            key = round(h, 15)
            if key not in self._cache:
                self._cache[key] = poly_input_propagator(self.A, self.B, h, order=2)
            Phi, G = self._cache[key]
            self._z = Phi @ self._z + G[0] @ p0 + G[1] @ p1 + G[2] @ p2
        # the inputs as reconstructed at the end of the step stay the current inputs
        for j in range(1, nc + 1):
            for a, b, c in (("w", "der_w", "der2_w"), ("wd", "der_wd", "der2_wd")):
                v, r, s = (self._inputs[f"{x}_{j}"] for x in (a, b, c))
                self._inputs[f"{a}_{j}"] = v + h * (r + 0.5 * h * s)
                self._inputs[f"{b}_{j}"] = r + h * s

    def _outputs_now(self):
        m = self.model
        nv, nc = self.nv, self.nc
        u, ud = self._z[:nv], self._z[nv:]
        w, wd = self._vec("w"), self._vec("wd")
        dw, dwd = self._vec("der_w"), self._vec("der_wd")
        Su = self.S @ u if nv else np.zeros(nc)
        Sud = self.S @ ud if nv else np.zeros(nc)
        Fdyn = -m.k * (Su - w) - m.c * (Sud - wd)
        if nv:
            udd = self.A[nv:] @ self._z + self.B[nv:] @ np.concatenate([w, wd])
            Sudd = self.S @ udd
        else:
            Sudd = np.zeros(nc)
        dF = -m.k * (Sud - dw) - m.c * (Sudd - dwd)
        x = m.x_ref0 + m.offsets + m.v * self._t
        out = {}
        for j in range(nc):
            out[f"x_{j + 1}"] = x[j]
            out[f"v_{j + 1}"] = m.v
            out[f"F_{j + 1}"] = m.P[j] + Fdyn[j]
            out[f"der_F_{j + 1}"] = dF[j]
        for i, d in enumerate(self.dofs):
            out[d] = u[i]
            out[f"{d}_dot"] = ud[i]
        return out

    @staticmethod
    def start_values(scenario) -> dict:
        sv = {}
        for i, d in enumerate(scenario.vehicle.dofs):
            sv[f"{d}_0"] = float(scenario.u0[i])
            sv[f"{d}_dot_0"] = float(scenario.ud0[i])
        return sv


class FakeBridge(_FakeBase):
    """An assumed-mode bridge slave (RK4 substeps, moving contacts).

    Parameters
    ----------
    scenario : vbfmu.scenario.Scenario
        Bridge, number of contacts and the convective option come from here.
    substeps : int, optional
        RK4 substeps per step; default: enough for ``omega_max dt <= 0.05``.
    """

    _state_names = ("_t", "_q", "_qd", "_inputs", "_x")

    def __init__(self, scenario, name: str = "bridge", substeps: int | None = None,
                 fail_at=None, fail_status="Discard"):
        super().__init__(name, fail_at, fail_status)
        br = scenario.bridge
        self.bridge = br
        self.basis = br.basis
        self.L = br.params.L
        self.n = br.n
        self.nc = scenario.vehicle.nc
        self.convective = bool(scenario.convective)
        J = range(1, self.nc + 1)
        inputs = [f"{p}_{j}" for p in ("x", "v", "F", "der_F", "der2_F") for j in J]
        outputs = ([f"{p}_{j}" for p in ("w", "wd", "der_w", "der_wd") for j in J]
                   + ["w_mid"] + [f"q{i + 1}" for i in range(self.n)]
                   + [f"qd{i + 1}" for i in range(self.n)])
        self._declare({"L": self.L}, inputs, outputs)
        self.Minv = np.linalg.inv(br.M)
        self.wmax = float(br.natural_frequencies().max())
        self.substeps = substeps
        self.phi_mid = self.basis.phi(0.5 * self.L)
        self._q = np.zeros(self.n)
        self._qd = np.zeros(self.n)
        self._x = np.zeros(self.nc)

    def _init_state(self):
        self._q = np.zeros(self.n)
        self._qd = np.zeros(self.n)
        self._x = self._vec("x")

    def _on_input(self, name, value):
        if name.startswith("x_"):
            self._x[int(name.split("_")[1]) - 1] = value

    def _vec(self, prefix):
        return np.array([self._inputs[f"{prefix}_{j}"] for j in range(1, self.nc + 1)])

    def _rows(self, x):
        phi, dphi, d2phi = self.basis.eval_all(np.atleast_1d(x))
        on = ((x >= 0.0) & (x <= self.L))[:, None]
        return np.where(on, phi, 0.0), np.where(on, dphi, 0.0), np.where(on, d2phi, 0.0)

    def _acc(self, x, F, q, qd):
        Phi, _, _ = self._rows(x)
        br = self.bridge
        return self.Minv @ (-Phi.T @ F - br.C @ qd - br.K @ q)

    def _step(self, h):
        x0, v = self._x.copy(), self._vec("v")
        F0, F1, F2 = self._vec("F"), self._vec("der_F"), self._vec("der2_F")
        n_sub = self.substeps or max(1, math.ceil(h * self.wmax / 0.05))
        dt = h / n_sub
        q, qd = self._q, self._qd

        def f(tau, q, qd):
            return qd, self._acc(x0 + v * tau, F0 + tau * (F1 + 0.5 * tau * F2), q, qd)

        tau = 0.0
        for _ in range(n_sub):
            k1q, k1v = f(tau, q, qd)
            k2q, k2v = f(tau + dt / 2, q + dt / 2 * k1q, qd + dt / 2 * k1v)
            k3q, k3v = f(tau + dt / 2, q + dt / 2 * k2q, qd + dt / 2 * k2v)
            k4q, k4v = f(tau + dt, q + dt * k3q, qd + dt * k3v)
            q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            qd = qd + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            tau += dt
        self._q, self._qd = q, qd
        self._x = x0 + v * h
        for j in range(1, self.nc + 1):
            Fv, r, s = (self._inputs[f"{p}_{j}"] for p in ("F", "der_F", "der2_F"))
            self._inputs[f"F_{j}"] = Fv + h * (r + 0.5 * h * s)
            self._inputs[f"der_F_{j}"] = r + h * s
            self._inputs[f"x_{j}"] = self._x[j - 1]

    def _outputs_now(self):
        x, v = self._x, self._vec("v")
        Phi, dPhi, d2Phi = self._rows(x)
        q, qd = self._q, self._qd
        qdd = self._acc(x, self._vec("F"), q, qd)
        w = Phi @ q
        dw = Phi @ qd + v * (dPhi @ q)
        if self.convective:
            wd = dw
            dwd = Phi @ qdd + 2 * v * (dPhi @ qd) + v * v * (d2Phi @ q)
        else:
            wd = Phi @ qd
            dwd = Phi @ qdd + v * (dPhi @ qd)
        out = {}
        for j in range(self.nc):
            out[f"w_{j + 1}"] = w[j]
            out[f"wd_{j + 1}"] = wd[j]
            out[f"der_w_{j + 1}"] = dw[j]
            out[f"der_wd_{j + 1}"] = dwd[j]
        out["w_mid"] = float(self.phi_mid @ q)
        for i in range(self.n):
            out[f"q{i + 1}"] = q[i]
            out[f"qd{i + 1}"] = qd[i]
        return out

    @staticmethod
    def start_values(scenario) -> dict:
        return {}
