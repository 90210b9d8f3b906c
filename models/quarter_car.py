"""The quarter car: body (sprung) mass on the suspension, wheel (unsprung) mass on the tire.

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
"""

from vbfmu.vehicles import G, Param, Tyre, VehicleMatrices, VehicleType, register_vehicle


def matrices(p, structure=None) -> VehicleMatrices:
    return VehicleMatrices(
        M=[[p.mu, 0], [0, p.ms]],
        C=[[p.cs, -p.cs], [-p.cs, p.cs]],
        K=[[p.ks, -p.ks], [-p.ks, p.ks]],
        tyres=(Tyre("wheel", "zu", 0, p.kt, p.ct),),
        gravity_load=[-p.mu * G, -p.ms * G])


TYPE = register_vehicle(VehicleType(
    name="quarter_car",
    doc="quarter car: body (sprung) and wheel (unsprung) mass; DOFs zu (wheel), zs (body)",
    params=(
        Param("ms", "kg", "body (sprung) mass", gt=0),
        Param("mu", "kg", "wheel (unsprung) mass", gt=0),
        Param("ks", "N/m", "suspension stiffness", ge=0),
        Param("cs", "N.s/m", "suspension damping", ge=0),
        Param("kt", "N/m", "tire stiffness", ge=0),
        Param("ct", "N.s/m", "tire damping", ge=0, default=0.0),
    ),
    dofs=("zu", "zs"),
    matrices=matrices,
    body_dof="zs",
    sketch=__doc__,
    module=__name__,
))
