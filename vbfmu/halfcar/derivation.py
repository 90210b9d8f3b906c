"""Equations of motion of the 5-DOF half car from its energies (seed Task 1, eqs. (1)-(30)).

The kinetic energy T, potential energy V and Rayleigh's dissipation function R are written
once, with the exact geometry of the rotating body (``x_f = xb + l2 sin(theta_b)``, ...).
The code then applies Lagrange's equations

    d/dt (dL/dq_i') - dL/dq_i + dR/dq_i' = Q_i = 0,     L = T - V,

to every coordinate and linearizes the result about the static equilibrium
(q = q' = 0, road y = y' = 0)::

    M = dE/dq'',   C = dE/dq',   K = dE/dq,   f = -(dE/dy) y - (dE/dy') y'

where E is the column of Lagrange's equations. Nothing is typed in by hand: the matrices
are whatever the energies give. :func:`derive` caches its result (one derivation per
process, about a second).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp
from sympy.physics.mechanics import dynamicsymbols
from sympy.physics.vector.printing import vlatex

from ..vehicles import VEHICLES

#: DOF names in matrix order (those of the registered ``halfcar_5dof`` type)
DOFS = ("x1", "x2", "xb", "theta_b", "xe")

#: parameter name (of the ``halfcar_5dof`` type) -> printed symbol name
PARAM_SYMBOLS = {
    "m": "m", "Mb": "M_b", "Ib": "I_b", "me": "m_e",
    "k": "k", "c": "c", "k1": "k_1", "c1": "c_1", "k2": "k_2", "c2": "c_2",
    "d": "d", "l1": "l_1", "l2": "l_2",
}
#: DOF name -> printed symbol name
DOF_SYMBOLS = {"x1": "x_1", "x2": "x_2", "xb": "x_b", "theta_b": "theta_b", "xe": "x_e"}


@dataclass(frozen=True)
class HalfCarDerivation:
    """The symbolic half-car model.

    Attributes
    ----------
    t : sympy.Symbol
        Time [s].
    params : dict[str, sympy.Symbol]
        One symbol per parameter of the ``halfcar_5dof`` vehicle type (``d`` real, the
        others positive).
    q : tuple of sympy expressions
        Generalized coordinates ``x1(t), x2(t), xb(t), theta_b(t), xe(t)``.
    y : tuple of sympy expressions
        Road elevations under the front and rear wheel ``y1(t), y2(t)`` [m].
    T, V, R : sympy expressions
        Kinetic energy [J], potential energy [J], Rayleigh dissipation function [W].
    equations : tuple of sympy expressions
        Lagrange's equation of each coordinate (left side; right side 0), nonlinear.
    M, C, K : sympy.Matrix, shape (5, 5)
        Linearized mass, damping and stiffness matrices.
    Ky, Cy : sympy.Matrix, shape (5, 2)
        Road input: ``f = Ky [y1, y2]^T + Cy [y1', y2']^T``.
    f : sympy.Matrix, shape (5, 1)
        Forcing vector in terms of ``y(t)`` and ``y'(t)``.
    """

    t: sp.Symbol
    params: dict
    q: tuple
    y: tuple
    T: sp.Expr
    V: sp.Expr
    R: sp.Expr
    equations: tuple
    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    Ky: sp.Matrix
    Cy: sp.Matrix
    f: sp.Matrix

    def numeric(self, values: dict) -> dict[str, np.ndarray]:
        """The matrices with the parameter ``values`` (by name) substituted.

        Returns
        -------
        dict
            ``"M"``, ``"C"``, ``"K"`` (5x5) and ``"Ky"``, ``"Cy"`` (5x2) as float arrays, SI.
        """
        subs = {s: float(values[name]) for name, s in self.params.items()}
        return {name: np.array(getattr(self, name).subs(subs).evalf(), dtype=float)
                for name in ("M", "C", "K", "Ky", "Cy")}

    def text(self) -> str:
        """Plain-text (ASCII pretty-printed) energies, matrices and forcing.

        A prime marks a time derivative (``x_1'`` is the front wheel's velocity).
        """
        plain = self._plain_subs()
        fmt = lambda e: sp.pretty(e.subs(plain), use_unicode=False, wrap_line=False)
        return self._render(fmt, latex=False)

    def latex(self) -> str:
        """The same as LaTeX (``\\dot{x}_{1}`` for time derivatives)."""
        return self._render(vlatex, latex=True)

    def _render(self, fmt, latex: bool) -> str:
        items = [("T", self.T), ("V", self.V), ("R", self.R),
                 ("M", self.M), ("C", self.C), ("K", self.K), ("f", self.f)]
        qs = ", ".join(DOF_SYMBOLS[n] for n in DOFS)
        head = (f"5-DOF half car, q = [{qs}] (front wheel, rear wheel, body heave, body "
                "pitch, engine); M q'' + C q' + K q = f; K stiffness [N/m], C damping "
                "[N s/m]; y_1, y_2 road elevation under the front and rear wheel [m].")
        if latex:
            return "\n\n".join([f"% {head}"] + [f"{n} = {fmt(e)}" for n, e in items]) + "\n"
        return "\n\n".join([head] + [f"{n} =\n{fmt(e)}" for n, e in items]) + "\n"

    def _plain_subs(self) -> dict:
        """q(t), q'(t), y(t), y'(t) -> plain symbols ``x_1``, ``x_1'`` (for printing)."""
        subs = {}
        for f in self.q + self.y:
            name = f.func.__name__
            subs[f.diff(self.t)] = sp.Symbol(f"{name}'")
        for f in self.q + self.y:
            subs[f] = sp.Symbol(f.func.__name__)
        return subs


def energies(t, q, y, P):
    """T, V and R of the half car (exact rigid-body geometry of the pitching body).

    Parameters
    ----------
    t : sympy.Symbol
    q : sequence of 5 functions of t
        x1, x2, xb, theta_b, xe.
    y : sequence of 2 functions of t
        Road elevation under the front (y1) and rear (y2) wheel.
    P : dict
        Parameter symbols by parameter name.
    """
    x1, x2, xb, th, xe = q
    y1, y2 = y
    xf = xb + P["l2"] * sp.sin(th)  # body point above the front wheel, eq. (2)
    xr = xb - P["l1"] * sp.sin(th)  # above the rear wheel, eq. (3)
    xt = xb + P["d"] * sp.sin(th)   # engine mount, eq. (4)
    D = lambda e: e.diff(t)
    half = sp.Rational(1, 2)
    T = half * (P["m"] * (D(x1) ** 2 + D(x2) ** 2) + P["Mb"] * D(xb) ** 2
                + P["Ib"] * D(th) ** 2 + P["me"] * D(xe) ** 2)  # eq. (11), NOTES reading
    V = half * (P["k"] * (x1 - y1) ** 2 + P["k"] * (x2 - y2) ** 2
                + P["k1"] * (xr - x2) ** 2 + P["k1"] * (xf - x1) ** 2
                + P["k2"] * (xe - xt) ** 2)  # eq. (12)
    R = half * (P["c"] * (D(x1) - D(y1)) ** 2 + P["c"] * (D(x2) - D(y2)) ** 2
                + P["c1"] * (D(xr) - D(x2)) ** 2 + P["c1"] * (D(xf) - D(x1)) ** 2
                + P["c2"] * (D(xe) - D(xt)) ** 2)  # eq. (13)
    return T, V, R


def lagrange_equations(T, V, R, t, q):
    """Left sides of Lagrange's equations ``d/dt dL/dq' - dL/dq + dR/dq'`` (Q_i = 0)."""
    L = T - V
    return tuple(L.diff(qi.diff(t)).diff(t) - L.diff(qi) + R.diff(qi.diff(t))
                 for qi in q)


def linearize(equations, t, q, y):
    """Linearize equations about q = q' = 0, y = y' = 0.

    Returns
    -------
    M, C, K : sympy.Matrix (n, n)
    Ky, Cy : sympy.Matrix (n, len(y))
        Forcing ``f = Ky y + Cy y'`` (moved to the right-hand side).
    """
    n, nr = len(q), len(y)
    a = sp.symbols(f"a0:{n}")
    v = sp.symbols(f"v0:{n}")
    u = sp.symbols(f"u0:{n}")
    Y = sp.symbols(f"Y0:{nr}")
    Yd = sp.symbols(f"Yd0:{nr}")
    subs = []  # highest derivatives first
    subs += [(qi.diff(t, 2), ai) for qi, ai in zip(q, a, strict=True)]
    subs += [(yi.diff(t, 2), 0) for yi in y]
    subs += [(qi.diff(t), vi) for qi, vi in zip(q, v, strict=True)]
    subs += [(yi.diff(t), ydi) for yi, ydi in zip(y, Yd, strict=True)]
    subs += [(qi, ui) for qi, ui in zip(q, u, strict=True)]
    subs += [(yi, Yi) for yi, Yi in zip(y, Y, strict=True)]
    E = sp.Matrix([e.subs(subs) for e in equations])
    zero = {s: 0 for s in (*a, *v, *u, *Y, *Yd)}
    if any(sp.expand(e.subs(zero)) != 0 for e in E):
        raise ArithmeticError("q = 0 is not an equilibrium of these equations")
    jac = lambda syms: E.jacobian(list(syms)).subs(zero).applyfunc(sp.expand)
    return jac(a), jac(v), jac(u), -jac(Y), -jac(Yd)


@lru_cache(maxsize=1)
def derive() -> HalfCarDerivation:
    """Derive the half car's linear equations of motion from T, V and R (cached)."""
    t = dynamicsymbols._t
    vt = VEHICLES["halfcar_5dof"]
    if vt.dof_names() != DOFS or {p.name for p in vt.params} != set(PARAM_SYMBOLS):
        raise RuntimeError("the halfcar_5dof vehicle type no longer has the seed's DOFs "
                           "and parameters")
    P = {name: sp.Symbol(sym, positive=True) for name, sym in PARAM_SYMBOLS.items()}
    P["d"] = sp.Symbol("d", real=True)  # the mount may sit behind the centre
    q = tuple(dynamicsymbols(DOF_SYMBOLS[name], real=True) for name in DOFS)
    y = tuple(dynamicsymbols(("y_1", "y_2"), real=True))
    T, V, R = energies(t, q, y, P)
    eqs = lagrange_equations(T, V, R, t, q)
    M, C, K, Ky, Cy = linearize(eqs, t, q, y)
    f = Ky * sp.Matrix(y) + Cy * sp.Matrix([yi.diff(t) for yi in y])
    return HalfCarDerivation(t=t, params=P, q=q, y=y, T=T, V=V, R=R, equations=eqs,
                             M=M, C=C, K=K, Ky=Ky, Cy=Cy, f=f)
