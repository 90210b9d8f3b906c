"""A single mass on one tire spring and damper: the simplest moving oscillator.

::

             z
       +-----^-----+
       |     m     |
       +-----------+
          |     |
         [k]   [c]          contact "wheel", offset 0
    ------o-----o------> x = x0 + v t   ground r(x) / bridge w(x, t)

DOF ``z``: vertical displacement of the mass from static equilibrium, up + [m]. On rigid
ground ``m z'' + c z' + k z = k r + c r'``; natural frequency ``sqrt(k/m)``.
"""

from vbfmu.vehicles import G, Param, Tyre, VehicleMatrices, VehicleType, register_vehicle


def matrices(p, structure=None) -> VehicleMatrices:
    return VehicleMatrices(M=[[p.m]], C=[[0]], K=[[0]],
                           tyres=(Tyre("wheel", "z", 0, p.k, p.c),),
                           gravity_load=[-p.m * G])


TYPE = register_vehicle(VehicleType(
    name="sprung_mass",
    doc="a single mass on one tire spring and damper",
    params=(
        Param("m", "kg", "mass", gt=0),
        Param("k", "N/m", "spring stiffness", ge=0),
        Param("c", "N.s/m", "damping", ge=0, default=0.0),
    ),
    dofs=("z",),
    matrices=matrices,
    body_dof="z",
    sketch=__doc__,
    module=__name__,
))
