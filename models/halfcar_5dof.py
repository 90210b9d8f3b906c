"""The seed's Task 1 vehicle: a 5-DOF half car with an engine on its own mount.

::

                           d
                  |<------------->|
                                  xe  [me]        engine on mount k2, c2 at +d
                                   |
                                 [k2][c2]
         rear  -l1       xb, theta_b  |       +l2  front
          o=====================[Mb, Ib]===========o        body (rigid, pitch theta_b)
          |                                        |
        [k1][c1]                                 [k1][c1]   suspension
          |                                        |
          x2 [m]                                   x1 [m]   wheels (tire-rim)
          |                                        |
        [k ][c ]                                 [k ][c ]   tires (the contacts)
          |                                        |
    ----- y2 ------------------------------------ y1 -----> road, vehicle moves to +x

DOFs, in this order (the seed's, docs/seed-notes.md): ``x1`` front wheel, ``x2`` rear
wheel, ``xb`` body heave at the body centre, ``theta_b`` body pitch (positive nose up),
``xe`` engine. Vertical displacements [m] (pitch [rad]) from static equilibrium, upward
positive. The front wheel sits ``l2`` ahead of the body centre, the rear wheel ``l1``
behind it and the engine mount ``d`` ahead of it; linearized geometry (small theta_b)::

    x_f = xb + l2 theta_b,   x_r = xb - l1 theta_b,   x_t = xb + d theta_b

Each element of coefficient s between ``a . x`` and ``b . x`` adds ``s (a - b)(a - b)^T``;
the same pattern gives the stiffness (k1, k2) and the damping (c1, c2) matrices. The
seed prints C and K with their labels swapped (docs/seed-notes.md). The tires (k, c) are the
contacts: 1 = ``front`` (offset +l2, on x1), 2 = ``rear`` (offset -l1, on x2); the
reference point is the body centre. :mod:`vbfmu.halfcar.derivation` derives the same
matrices from the energies by Lagrange's equations (tested equal, symbolically).
"""

from vbfmu.vehicles import G, Param, Tyre, VehicleMatrices, VehicleType, register_vehicle


def _elements(p, s_suspension, s_mount):
    """Matrix of the two suspensions (coefficient s_suspension each) and the mount."""
    front = (-1, 0, 1, p.l2, 0)    # x_f - x1
    rear = (0, -1, 1, -p.l1, 0)    # x_r - x2
    mount = (0, 0, -1, -p.d, 1)    # xe - x_t
    return [[s_suspension * (front[i] * front[j] + rear[i] * rear[j])
             + s_mount * mount[i] * mount[j] for j in range(5)] for i in range(5)]


def matrices(p, structure=None) -> VehicleMatrices:
    z = 0 * p.m
    M = [[p.m if i == j else z for j in range(5)] for i in range(5)]
    M[2][2], M[3][3], M[4][4] = p.Mb, p.Ib, p.me
    return VehicleMatrices(
        M=M, C=_elements(p, p.c1, p.c2), K=_elements(p, p.k1, p.k2),
        tyres=(Tyre("front", "x1", p.l2, p.k, p.c), Tyre("rear", "x2", -p.l1, p.k, p.c)),
        gravity_load=[-G * p.m, -G * p.m, -G * p.Mb, z, -G * p.me])


#: the seed's values (Task 1, section 1.3)
SEED = {"m": 75.0, "Mb": 1650.0, "Ib": 2330.0, "me": 200.0, "k": 2.5e5, "c": 1.48e3,
        "k1": 2.5e5, "c1": 2.73e3, "k2": 1.3e5, "c2": 1.02e3, "d": 1.65, "l1": 1.4,
        "l2": 1.3}

TYPE = register_vehicle(VehicleType(
    name="halfcar_5dof",
    doc="the seed's Task 1 half car with engine (DOFs x1, x2, xb, theta_b, xe)",
    params=(
        Param("m", "kg", "wheel (tire-rim) mass", gt=0),
        Param("Mb", "kg", "body mass", gt=0),
        Param("Ib", "kg.m2", "body pitch inertia", gt=0),
        Param("me", "kg", "engine mass", gt=0),
        Param("k", "N/m", "tire stiffness", ge=0),
        Param("c", "N.s/m", "tire damping", ge=0),
        Param("k1", "N/m", "suspension stiffness", ge=0),
        Param("c1", "N.s/m", "suspension damping", ge=0),
        Param("k2", "N/m", "engine mount stiffness", ge=0),
        Param("c2", "N.s/m", "engine mount damping", ge=0),
        Param("d", "m", "engine mount position ahead of the body centre"),
        Param("l1", "m", "rear wheel distance behind the body centre", gt=0),
        Param("l2", "m", "front wheel distance ahead of the body centre", gt=0),
    ),
    dofs=("x1", "x2", "xb", "theta_b", "xe"),
    matrices=matrices,
    body_dof="xb",
    angular_dofs=("theta_b",),
    sketch=__doc__,
    module=__name__,
))
