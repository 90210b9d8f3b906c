"""More vehicles on the common contact interface: sprung mass, quarter car, any linear one.

Each factory returns a :class:`~vbfmu.physics.vehicle.LinearVehicle` (internal matrices,
tires excluded, plus its contacts), so every vehicle runs on every ground. The checks of
:func:`linear` are public (:func:`check_matrices`) so the experiment schema reports the
same errors before anything is built.
"""

from __future__ import annotations

import numpy as np

from .vehicle import Contact, G, LinearVehicle


def sprung_mass(m, k, c) -> LinearVehicle:
    """A single mass on one tire spring and damper: the simplest moving oscillator.

    ::

                 z
           +-----^-----+
           |     m     |
           +-----------+
              |     |
             [k]   [c]          contact "wheel", offset 0
        ------o-----o------> x = x0 + v t   ground r(x) / bridge w(x, t)

    DOFs: ``z`` (vertical displacement of the mass from static equilibrium, up +) [m].
    On rigid ground: ``m z'' + c z' + k z = k r + c r'``, natural frequency ``sqrt(k/m)``.

    Parameters
    ----------
    m : float
        Mass [kg], > 0.
    k : float
        Spring stiffness [N/m], >= 0.
    c : float
        Damping [N s/m], >= 0.
    """
    _positive("sprung_mass", m=m)
    _non_negative("sprung_mass", k=k, c=c)
    z = np.zeros((1, 1))
    return LinearVehicle("sprung_mass", ("z",), [[float(m)]], z, z,
                         (Contact("wheel", 0.0, 0, float(k), float(c)),),
                         gravity_load=[-float(m) * G])


def quarter_car(ms, mu, ks, cs, kt, ct=0.0) -> LinearVehicle:
    """The quarter car: body (sprung) mass on the suspension, wheel (unsprung) mass on
    the tire.

    ::

                 zs
           +-----^-----+
           |    ms     |     body (sprung mass)
           +-----------+
              |     |
            [ks]  [cs]       suspension
              |     |
           +-----^-----+
           |    mu     |     wheel (unsprung mass)
           +-----zu----+
              |     |
            [kt]  [ct]       tire, contact "wheel", offset 0
        ------o-----o------> x = x0 + v t   ground r(x) / bridge w(x, t)

    DOFs, in this order: ``zu`` wheel, ``zs`` body (vertical displacements from static
    equilibrium, up +) [m]. The tire acts on ``zu``. On rigid ground::

        M = diag(mu, ms),  K = [[ks + kt, -ks], [-ks, ks]],  C = [[cs + ct, -cs], [-cs, cs]]

    Parameters
    ----------
    ms : float
        Body (sprung) mass [kg], > 0.
    mu : float
        Wheel (unsprung) mass [kg], > 0.
    ks, cs : float
        Suspension stiffness [N/m] and damping [N s/m], >= 0.
    kt, ct : float
        Tire stiffness [N/m] and damping [N s/m], >= 0.
    """
    _positive("quarter_car", ms=ms, mu=mu)
    _non_negative("quarter_car", ks=ks, cs=cs, kt=kt, ct=ct)
    ks, cs = float(ks), float(cs)
    M = np.diag([float(mu), float(ms)])
    K = ks * np.array([[1.0, -1.0], [-1.0, 1.0]])
    C = cs * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return LinearVehicle("quarter_car", ("zu", "zs"), M, C, K,
                         (Contact("wheel", 0.0, 0, float(kt), float(ct)),),
                         gravity_load=[-float(mu) * G, -float(ms) * G])


def linear(M, C, K, contacts, dofs=None, gravity_load=None, name="linear") -> LinearVehicle:
    """Any linear vehicle: bring your own ``M``, ``C``, ``K`` and contacts.

    ::

           +---------------------------------------+
           |  M u'' + C u' + K u = sum_j e_dj f_j  |   internal matrices, tires excluded
           +---------------------------------------+
              | dof d_1           | dof d_2   ...
             [k_1] [c_1]         [k_2] [c_2]          tire elements of the contacts
        ------o------------------o---------------> x_j = x0 + offset_j + v t

    DOFs: ``dofs`` (default ``q1``, ``q2``, ...), from static equilibrium, in the order of
    the matrices. Contact j's tire spring ``k_j`` and damper ``c_j`` join DOF ``d_j`` to
    the ground, ``offset_j`` metres ahead of the reference point.

    Parameters
    ----------
    M, C, K : array_like, shape (nv, nv)
        Internal mass [kg, kg m^2], damping [N s/m] and stiffness [N/m] matrices, tires
        excluded. M symmetric positive definite, C and K symmetric positive semidefinite.
    contacts : sequence of Contact or mapping
        Each with ``dof`` (index 0..nv-1 or DOF name), ``offset`` [m], ``k`` [N/m],
        ``c`` [N s/m] and optionally ``name`` (default ``c1``, ``c2``, ...).
    dofs : sequence of str, optional
        DOF names.
    gravity_load : array_like, shape (nv,), optional
        Generalized gravity force on each DOF [N or N m], up + (default: zero, so the
        ``gravity`` option adds no weight). For translational DOFs it is ``-m_i g``.
    name : str
        Registry name kept on the vehicle.

    Raises
    ------
    ValueError
        Shapes differ, a matrix is not symmetric, M is not positive definite, C or K is
        not positive semidefinite, a contact DOF is out of range, names repeat, or the
        vehicle has a free rigid-body motion on rigid ground (K plus tires singular).
    """
    M, C, K = check_matrices(M, C, K)
    nv = M.shape[0]
    dofs = tuple(f"q{i + 1}" for i in range(nv)) if dofs is None else tuple(map(str, dofs))
    if len(dofs) != nv:
        raise ValueError(f"dofs has {len(dofs)} names, the matrices have {nv} DOFs")
    if len(set(dofs)) != nv:
        raise ValueError(f"dofs names must be unique, got {list(dofs)}")
    cs = []
    for j, c in enumerate(contacts):
        if isinstance(c, Contact):
            cs.append(c)
            continue
        c = dict(c)
        dof = resolve_dof(c.get("dof"), dofs, f"contacts[{j}].dof")
        cs.append(Contact(str(c.get("name", f"c{j + 1}")), float(c.get("offset", 0.0)), dof,
                          float(c.get("k", 0.0)), float(c.get("c", 0.0)),
                          float(c.get("preload", 0.0))))
    if not cs:
        raise ValueError("contacts: a vehicle needs at least one contact")
    names = [c.name for c in cs]
    if len(set(names)) != len(names):
        raise ValueError(f"contacts names must be unique, got {names}")
    for j, c in enumerate(cs):
        if c.dof is None or not (0 <= c.dof < nv):
            raise ValueError(f"contacts[{j}].dof = {c.dof} out of range 0..{nv - 1}")
        if not (np.isfinite(c.offset) and np.isfinite(c.k) and np.isfinite(c.c)):
            raise ValueError(f"contacts[{j}]: offset, k and c must be finite")
        if c.k < 0 or c.c < 0:
            raise ValueError(f"contacts[{j}]: tire k and c must be >= 0, got k = {c.k}, "
                             f"c = {c.c}")
    if gravity_load is not None:
        gravity_load = np.asarray(gravity_load, dtype=float).ravel()
        if gravity_load.shape != (nv,) or not np.all(np.isfinite(gravity_load)):
            raise ValueError(f"gravity_load must be {nv} finite numbers")
    veh = LinearVehicle(str(name), dofs, M, C, K, tuple(cs), gravity_load=gravity_load)
    _, _, Kt = veh.rigid_ground_matrices()
    if np.linalg.matrix_rank(Kt, tol=1e-12 * max(1.0, np.abs(Kt).max())) < nv:
        raise ValueError("K plus the tire springs is singular: the vehicle has a free "
                         "rigid-body motion on rigid ground (add tire springs or "
                         "suspension stiffness)")
    return veh


# ---------------------------------------------------------------------------------------
# checks shared with the experiment schema
# ---------------------------------------------------------------------------------------


def check_square(A, key: str, nv: int | None = None) -> np.ndarray:
    """``A`` as a finite square float matrix (of size ``nv`` if given), else ValueError."""
    try:
        A = np.array(A, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{key} must be a square matrix of numbers (list of rows)") from None
    if A.ndim == 0 and nv in (None, 1):
        A = A.reshape(1, 1)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"{key} must be a non-empty square matrix, got shape {A.shape}")
    if nv is not None and A.shape[0] != nv:
        raise ValueError(f"{key} is {A.shape[0]}x{A.shape[0]}, M is {nv}x{nv}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{key} must hold finite numbers")
    return A


def check_symmetric(A, key: str, rtol: float = 1e-9) -> None:
    """ValueError naming the largest asymmetric entry of ``A``."""
    scale = max(float(np.abs(A).max()), np.finfo(float).tiny)
    D = np.abs(A - A.T)
    if D.max() > rtol * scale:
        i, j = np.unravel_index(int(np.argmax(D)), D.shape)
        raise ValueError(f"{key} must be symmetric: {key}[{i}][{j}] = {A[i, j]:g} but "
                         f"{key}[{j}][{i}] = {A[j, i]:g}")


def check_definite(A, key: str, strict: bool, rtol: float = 1e-10) -> None:
    """ValueError if symmetric ``A`` is not positive (semi)definite."""
    ev = np.linalg.eigvalsh(A)
    scale = max(float(np.abs(ev).max()), np.finfo(float).tiny)
    lo = float(ev.min())
    if strict and not lo > rtol * scale:
        raise ValueError(f"{key} must be positive definite: smallest eigenvalue {lo:g}")
    if not strict and lo < -rtol * scale:
        raise ValueError(f"{key} must be positive semidefinite: smallest eigenvalue {lo:g}")


def check_matrices(M, C, K):
    """Validate a linear vehicle's ``M``, ``C``, ``K``; return them as float arrays.

    M symmetric positive definite; C, K symmetric positive semidefinite; same size.
    """
    M = check_square(M, "M")
    nv = M.shape[0]
    C = check_square(C, "C", nv)
    K = check_square(K, "K", nv)
    for A, key in ((M, "M"), (C, "C"), (K, "K")):
        check_symmetric(A, key)
    check_definite(M, "M", strict=True)
    check_definite(C, "C", strict=False)
    check_definite(K, "K", strict=False)
    return M, C, K


def resolve_dof(dof, dofs, key: str) -> int:
    """A contact's DOF given as 0-based index or DOF name, as an index (ValueError if bad)."""
    nv = len(dofs)
    if isinstance(dof, str):
        if dof not in dofs:
            raise ValueError(f"{key} = {dof!r} is not a DOF; allowed: {list(dofs)} or "
                             f"0..{nv - 1}")
        return dofs.index(dof)
    if isinstance(dof, bool) or dof is None or int(dof) != dof:
        raise ValueError(f"{key} must be a DOF index 0..{nv - 1} or name, got {dof!r}")
    if not (0 <= int(dof) < nv):
        raise ValueError(f"{key} = {dof} out of range 0..{nv - 1}")
    return int(dof)


def _positive(who, **kw):
    for k, v in kw.items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{who} {k} must be > 0, got {v}")


def _non_negative(who, **kw):
    for k, v in kw.items():
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{who} {k} must be >= 0, got {v}")
