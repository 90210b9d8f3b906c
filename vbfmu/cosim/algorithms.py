"""Master algorithms: how the two units advance over one communication step.

An algorithm is a strategy object registered by name in :data:`ALGORITHMS`
(``jacobi``, ``gauss-seidel``, ``iterative``); :func:`make_algorithm` is the factory.
The master owns the communication grid, the events, recording, stability checks and
the run's status; an algorithm only advances the units from ``t`` to ``t1``.

Subclass contract (like :class:`scipy.integrate.OdeSolver`):

1. set :attr:`Algorithm.name` and register the class with :func:`register`;
2. implement :meth:`Algorithm._step_impl(t, t1)`: on entry the
   :class:`~vbfmu.cosim.coupling.Coupling` holds both units' outputs at ``t`` (the newest
   ring rows ``co``, ``go``; after an event, those just after it) and its links hold
   samples up to ``t``; on return both units are at ``t1`` and their outputs at ``t1``
   were read (``read_vehicle``, ``read_ground``), which adds them as the newest samples;
3. count work in :attr:`counters` (``doStep`` calls, iterations, rollbacks); the master
   reads them through :meth:`Algorithm.counts`;
4. never change the communication points and never swallow an
   :class:`~vbfmu.errors.FmuCallError`.

Events (the impulse, a contact entering the span) are the master's: it applies them at
the communication point, before the step.

Gauss-Seidel steps the vehicle first: the vehicle has direct feedthrough (``F_j``
depends on ``w_j``, ``wd_j``) while the ground's outputs depend only on its state, and
the vehicle is the fast, light unit, so it should receive the slow ground motion
extrapolated and the ground the fast contact force interpolated over the step.
"""

from __future__ import annotations

import numpy as np

from .coupling import Coupling

ALGORITHMS: dict[str, type[Algorithm]] = {}


def register(cls):
    """Class decorator registering an algorithm under ``cls.name``."""
    ALGORITHMS[cls.name] = cls
    return cls


def make_algorithm(name, coupling: Coupling, **options) -> Algorithm:
    """Build the algorithm ``name`` (a registry key or an :class:`Algorithm` subclass).

    Raises
    ------
    ValueError
        Unknown name.
    """
    if isinstance(name, type) and issubclass(name, Algorithm):
        return name(coupling, **options)
    try:
        cls = ALGORITHMS[name]
    except KeyError:
        raise ValueError(f"unknown master algorithm {name!r}; allowed: "
                         f"{sorted(ALGORITHMS)}") from None
    return cls(coupling, **options)


class Algorithm:
    """Base class of a master algorithm (see the module docstring for the contract).

    Parameters
    ----------
    coupling : Coupling
    """

    name = ""

    def __init__(self, coupling: Coupling, **options):
        if options:
            raise ValueError(f"{self.name}: unknown options {sorted(options)}")
        self.c = coupling
        self.counters = {"doStep_vehicle": 0, "doStep_ground": 0}

    def counts(self) -> dict:
        """The work counters of the run so far."""
        return dict(self.counters)

    def step(self, t: float, t1: float) -> None:
        """Advance both units from ``t`` to ``t1`` [s]."""
        self._step_impl(t, t1)

    def _step_impl(self, t, t1):
        raise NotImplementedError

    # shared pieces --------------------------------------------------------------------
    def _vehicle_step(self, t, t1, replace=False):
        c = self.c
        c.send_vehicle(t)
        c.vehicle.doStep(t, t1 - t)
        self.counters["doStep_vehicle"] += 1
        c.read_vehicle(t1, replace)

    def _ground_step(self, t, t1, replace=False):
        c = self.c
        c.send_ground(t)
        c.ground.doStep(t, t1 - t)
        self.counters["doStep_ground"] += 1
        c.read_ground(t1, replace)


class _FlatLoop(Algorithm):
    """Base of the explicit schemes: the hot loop's objects looked up once."""

    def __init__(self, coupling: Coupling, **options):
        super().__init__(coupling, **options)
        c = coupling
        # the hot loop, flattened: bound methods and objects looked up once
        self._fast = (c.vring, c.gring, c.to_vehicle, c.to_ground, c.veh_in, c.gnd_in,
                      c.vehicle.doStep, c.ground.doStep)
        self._n = [0]  # fast-path steps, each one doStep per unit
        # the step as a closure over those objects: what _step_impl does, with no
        # attribute lookups left (the master's own cost per step is what it saves)
        self._step_impl = self._compile()

    def _compile(self):
        return type(self)._step_impl.__get__(self)

    def counts(self) -> dict:
        k = dict(self.counters)
        k["doStep_vehicle"] += self._n[0]
        k["doStep_ground"] += self._n[0]
        return k


@register
class GaussSeidel(_FlatLoop):
    """Sequential: the vehicle steps on the extrapolated ground motion, then the ground
    steps on the contact force interpolated between the vehicle's outputs."""

    name = "gauss-seidel"

    def _step_impl(self, t, t1):
        vring, gring, to_v, to_g, vin, gin, vstep, gstep = self._fast
        h = t1 - t
        to_v.fill(t)
        vin.send()
        vstep(t, h)
        to_g.push(vring.read(t1))
        to_g.fill(t)
        gin.send()
        gstep(t, h)
        to_v.push(gring.read(t1))
        self._n[0] += 1

    def _compile(self):
        vring, gring, to_v, to_g, vin, gin, vstep, gstep = self._fast
        vfill, vsend, vread, vpush = to_v.fill, vin.send, vring.read, to_v.push
        gfill, gsend, gread, gpush = to_g.fill, gin.send, gring.read, to_g.push
        n = self._n

        def step(t, t1):
            h = t1 - t
            vfill(t)
            vsend()
            vstep(t, h)
            gpush(vread(t1))
            gfill(t)
            gsend()
            gstep(t, h)
            vpush(gread(t1))
            n[0] += 1
        return step


@register
class Jacobi(_FlatLoop):
    """Parallel: both units step on inputs extrapolated from the outputs at ``t``."""

    name = "jacobi"

    def _step_impl(self, t, t1):
        vring, gring, to_v, to_g, vin, gin, vstep, gstep = self._fast
        # both take their inputs from the samples at t before either output changes
        to_v.fill(t)
        vin.send()
        to_g.fill(t)
        gin.send()
        h = t1 - t
        vstep(t, h)
        gstep(t, h)
        self._n[0] += 1
        to_g.push(vring.read(t1))
        to_v.push(gring.read(t1))


@register
class Iterative(Algorithm):
    """Fixed-point iteration of the Gauss-Seidel step with rollback through FMU state.

    The first pass is a Gauss-Seidel step; each further pass restores both units to
    ``t`` (fmi2SetFMUstate) and repeats the step with the vehicle's input now
    *interpolated* through the ground's latest outputs at ``t1``, until the coupling
    signals at ``t1`` change by less than ``tol`` relative to their size, or ``max_iter``
    passes.

    Parameters
    ----------
    max_iter : int
        Maximum passes per step (>= 1).
    tol : float
        Relative change of the coupling signals that ends the iteration.
    """

    name = "iterative"

    def __init__(self, coupling: Coupling, max_iter: int = 3, tol: float = 1e-10):
        super().__init__(coupling)
        if max_iter < 1:
            raise ValueError("iterative: max_iter must be >= 1")
        for unit in (coupling.vehicle, coupling.ground):
            if not unit.can_get_set_state:
                from ..errors import FmuCallError

                raise FmuCallError(unit.name, "fmi2GetFMUstate",
                                   "the iterative algorithm needs canGetAndSetFMUstate")
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.counters.update(iterations=0, rollbacks=0, not_converged=0)

    def _coupled(self):
        c = self.c
        nc = c.nc
        return np.concatenate([c.co[:nc], c.go[:2 * nc]])

    def _step_impl(self, t, t1):
        c = self.c
        if self.max_iter == 1:
            self._vehicle_step(t, t1)
            self._ground_step(t, t1)
            self.counters["iterations"] += 1
            return
        sv = c.vehicle.getFMUstate()
        sg = c.ground.getFMUstate()
        try:
            self._vehicle_step(t, t1)
            self._ground_step(t, t1)
            self.counters["iterations"] += 1
            prev = self._coupled()
            converged = False
            for _ in range(1, self.max_iter):
                c.vehicle.setFMUstate(sv)
                c.ground.setFMUstate(sg)
                self.counters["rollbacks"] += 1
                self._vehicle_step(t, t1, replace=True)
                self._ground_step(t, t1, replace=True)
                self.counters["iterations"] += 1
                cur = self._coupled()
                scale = float(np.max(np.abs(cur))) + 1e-300
                change = float(np.max(np.abs(cur - prev)))
                prev = cur
                if change <= self.tol * scale:
                    converged = True
                    break
            if not converged:
                self.counters["not_converged"] += 1
        finally:
            c.vehicle.freeFMUstate(sv)
            c.ground.freeFMUstate(sg)
