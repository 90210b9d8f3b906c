"""Assumed-mode bases (admissible functions) for a beam of length L.

A basis evaluates the row of admissible functions ``phi(x) = [phi_1(x) .. phi_n(x)]`` and
its first two derivatives, and gives the closed-form mass and stiffness integrals

    M_b = rho * int_0^L phi^T phi dx,     K_b = EI * int_0^L phi''^T phi'' dx.

Bases are registered by ``(support, name)`` in :data:`BASES`; :func:`make_basis` is the
factory used everywhere (monolithic solver, bridge FMU, analyses).

Seed basis (clamped-clamped, Task 2)::

    phi_k(x) = 1 - cos(2 k pi x / L),   k = 1..n

It is symmetric about mid-span for every k, so it can never represent an antisymmetric
mode (see shared/seed/NOTES.md); it stays as the seed's option.
"""

from __future__ import annotations

import numpy as np

BASES: dict[tuple[str, str], type[Basis]] = {}

SUPPORTS = ("clamped-clamped", "simply-supported")


def register(support: str, name: str):
    """Class decorator registering a basis under ``(support, name)``."""

    def deco(cls):
        BASES[(support, name)] = cls
        cls.support = support
        cls.name = name
        return cls

    return deco


def make_basis(support: str, name: str, n: int, L: float) -> Basis:
    """Build the basis ``name`` for ``support`` with ``n`` terms on a span ``L`` [m].

    Raises
    ------
    ValueError
        For an unknown (support, name) pair, n < 1 or L <= 0.
    """
    try:
        cls = BASES[(support, name)]
    except KeyError:
        known = ", ".join(f"{s}/{b}" for s, b in sorted(BASES))
        raise ValueError(f"unknown basis {support}/{name}; known: {known}") from None
    return cls(n, L)


class Basis:
    """Base class of a set of admissible functions on [0, L].

    Subclass contract:

    1. implement :meth:`_eval` returning ``(phi, dphi, d2phi)`` for a 1-D array ``x``,
       each of shape ``(len(x), n)``;
    2. implement :meth:`mass_integrals` (``int phi^T phi dx``, shape (n, n)) and
       :meth:`stiffness_integrals` (``int phi''^T phi'' dx``); closed forms where they
       exist, cross-checked by Gauss-Legendre quadrature in the tests;
    3. every function satisfies the support's geometric boundary conditions.

    Parameters
    ----------
    n : int
        Number of terms, n >= 1.
    L : float
        Span [m], L > 0.
    """

    support: str = ""
    name: str = ""

    def __init__(self, n: int, L: float):
        if int(n) != n or n < 1:
            raise ValueError(f"number of bridge terms n must be an integer >= 1, got {n}")
        if not (L > 0 and np.isfinite(L)):
            raise ValueError(f"span L must be > 0 m, got {L}")
        self.n = int(n)
        self.L = float(L)
        self.k = np.arange(1, self.n + 1, dtype=float)

    # -- evaluation -------------------------------------------------------------------
    def _eval(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def phi(self, x):
        """Admissible functions at ``x`` [m]: shape (n,) for a scalar, (len(x), n) else."""
        return self._pick(x, 0)

    def dphi(self, x):
        """First derivative d(phi)/dx [1/m] at ``x``."""
        return self._pick(x, 1)

    def d2phi(self, x):
        """Second derivative d2(phi)/dx2 [1/m^2] at ``x``."""
        return self._pick(x, 2)

    def eval_all(self, x):
        """``(phi, dphi, d2phi)`` at ``x`` in one pass (same shapes as :meth:`phi`)."""
        scalar = np.ndim(x) == 0
        out = self._eval(np.atleast_1d(np.asarray(x, dtype=float)))
        return tuple(o[0] for o in out) if scalar else out

    def _pick(self, x, i):
        scalar = np.ndim(x) == 0
        out = self._eval(np.atleast_1d(np.asarray(x, dtype=float)))[i]
        return out[0] if scalar else out

    # -- integrals --------------------------------------------------------------------
    def mass_integrals(self) -> np.ndarray:
        """``int_0^L phi^T phi dx`` [m], shape (n, n)."""
        raise NotImplementedError

    def stiffness_integrals(self) -> np.ndarray:
        """``int_0^L phi''^T phi'' dx`` [1/m^3], shape (n, n)."""
        raise NotImplementedError

    def __repr__(self):
        return f"{type(self).__name__}(n={self.n}, L={self.L})"


@register("clamped-clamped", "cosine")
class CosineBasis(Basis):
    """The seed's clamped-clamped basis ``phi_k = 1 - cos(2 k pi x / L)``.

    Closed forms (a_k = 2 k pi / L)::

        int phi_i phi_j dx   = L (1 + delta_ij / 2)
        int phi_i'' phi_j''  = a_i^4 L / 2 delta_ij
    """

    def _eval(self, x):
        a = 2.0 * np.pi * self.k / self.L
        ax = np.outer(x, a)
        c, s = np.cos(ax), np.sin(ax)
        return 1.0 - c, a * s, a * a * c

    def mass_integrals(self):
        return self.L * (np.ones((self.n, self.n)) + 0.5 * np.eye(self.n))

    def stiffness_integrals(self):
        a = 2.0 * np.pi * self.k / self.L
        return np.diag(a**4 * self.L / 2.0)


@register("simply-supported", "sine")
class SineBasis(Basis):
    """Simply-supported eigenfunctions ``phi_k = sin(k pi x / L)`` (complete, exact modes).

    Closed forms (b_k = k pi / L)::

        int phi_i phi_j dx  = L / 2 delta_ij
        int phi_i'' phi_j'' = b_i^4 L / 2 delta_ij
    """

    def _eval(self, x):
        b = np.pi * self.k / self.L
        bx = np.outer(x, b)
        s, c = np.sin(bx), np.cos(bx)
        return s, b * c, -b * b * s

    def mass_integrals(self):
        return np.eye(self.n) * self.L / 2.0

    def stiffness_integrals(self):
        b = np.pi * self.k / self.L
        return np.diag(b**4 * self.L / 2.0)
