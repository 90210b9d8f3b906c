"""Moving contacts on an assumed-mode bridge: the rows of admissible functions under
the contacts, from which the ground motion under each contact (``phi q``) and the
generalized force on the bridge (``-phi^T F``) are formed.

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
