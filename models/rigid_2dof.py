"""The seed's Task 2 car: a rigid body on two spring-damper contacts.

::

          y1 (rear)                 y2 (front)
           |<---------- a ---------->|
           o=========== m, I ========o      body: y_c = (y1+y2)/2, theta = (y2-y1)/a
           |                         |
          [k1] [c1]               [k2] [c2]
    ------ x = v t ------------- x = v t + a -----> ground w(x, t)

DOFs are the body's vertical displacements above the rear (``y1``) and front (``y2``)
contacts [m], from static equilibrium, up positive. Reference point: the rear contact
(offsets 0 and a). With the body's heave ``y_c`` and pitch ``theta`` the kinetic energy
``m y_c'^2 / 2 + I theta'^2 / 2`` gives the mass matrix::

    M = [[m/4 + I/a^2, m/4 - I/a^2], [m/4 - I/a^2, m/4 + I/a^2]]

(seed eqs. (46)-(50)); the body has no internal springs: K = C = 0, the tires are the
contacts.
"""

from vbfmu.vehicles import G, Param, Tyre, VehicleMatrices, VehicleType, register_vehicle


def matrices(p, structure=None) -> VehicleMatrices:
    pp = p.m / 4 + p.I / p.a**2
    q = p.m / 4 - p.I / p.a**2
    zero = [[0, 0], [0, 0]]
    return VehicleMatrices(
        M=[[pp, q], [q, pp]], C=zero, K=zero,
        tyres=(Tyre("rear", "y1", 0, p.k1, p.c1), Tyre("front", "y2", p.a, p.k2, p.c2)),
        gravity_load=[-p.m * G / 2, -p.m * G / 2])


TYPE = register_vehicle(VehicleType(
    name="rigid_2dof",
    doc="the seed's Task 2 car: a rigid body on two spring-damper contacts",
    params=(
        Param("m", "kg", "mass", gt=0),
        Param("I", "kg.m2", "pitch moment of inertia about the centre", gt=0),
        Param("a", "m", "distance between rear and front contact", gt=0),
        Param("k1", "N/m", "rear spring stiffness", ge=0),
        Param("k2", "N/m", "front spring stiffness", ge=0),
        Param("c1", "N.s/m", "rear damping", ge=0),
        Param("c2", "N.s/m", "front damping", ge=0),
    ),
    dofs=("y1", "y2"),
    matrices=matrices,
    body_dof=None,
    sketch=__doc__,
    module=__name__,
))
