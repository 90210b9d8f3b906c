"""Moving contacts on an assumed-mode bridge: what the ground does under each contact,
and the generalized force the contacts put on the bridge.

A contact off the span (x < 0 or x > L) rides on rigid ground: w = 0 there and it puts
no force on the bridge.
"""

from __future__ import annotations

import numpy as np

from .basis import Basis


def on_span(x, L: float) -> np.ndarray:
    """Boolean mask of contact positions ``x`` [m] lying on the span [0, L]."""
    x = np.asarray(x, dtype=float)
    return (x >= 0.0) & (x <= L)


def contact_rows(basis: Basis, x) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``phi(x_j)`` and ``phi'(x_j)`` for contacts at ``x`` [m], zero off the span.

    Returns
    -------
    Phi, dPhi : ndarray, shape (nc, n)
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    phi, dphi, _ = basis.eval_all(x)
    mask = on_span(x, basis.L)[:, None]
    return np.where(mask, phi, 0.0), np.where(mask, dphi, 0.0)


def ground_motion(basis: Basis, q, qd, x, v, convective: bool = False):
    """Bridge deflection and its total time derivative under contacts at ``x``.

    Parameters
    ----------
    basis : Basis
    q, qd : ndarray, shape (n,)
        Bridge coordinates and their rates.
    x : ndarray, shape (nc,)
        Contact positions [m].
    v : float or ndarray
        Contact speeds [m/s].
    convective : bool
        Include ``v dw/dx`` in the velocity (the seed drops it).

    Returns
    -------
    w, wd : ndarray, shape (nc,)
        Deflection [m] and velocity [m/s] under each contact.
    """
    Phi, dPhi = contact_rows(basis, x)
    w = Phi @ q
    wd = Phi @ qd
    if convective:
        wd = wd + np.asarray(v, dtype=float) * (dPhi @ q)
    return w, wd


def bridge_load(basis: Basis, x, F) -> np.ndarray:
    """Generalized force on the bridge coordinates from contact forces ``F`` [N].

    ``Q_b = -sum_j phi(x_j)^T F_j`` (F compression positive, w upward positive).
    """
    Phi, _ = contact_rows(basis, x)
    return -Phi.T @ np.asarray(F, dtype=float)
