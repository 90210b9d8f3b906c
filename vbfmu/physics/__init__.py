"""Numpy-only physics of vehicles, bridges and their contacts.

This subpackage is the single definition of the physics. It imports nothing but numpy
and the standard library, because the FMU build bundles it into every FMU: an FMU must
run in a Python environment that has only numpy installed.

Conventions (SI units throughout)
---------------------------------
* Vertical displacements (vehicle DOFs ``u``, bridge deflection ``w``, road profile ``r``)
  are positive **upward**; vehicle DOFs are measured from static equilibrium.
* Positions ``x`` along the bridge run from the left support (x = 0) to the right (x = L);
  vehicles travel towards +x at constant speed ``v``.
* Contact force ``F_j`` is the force the vehicle exerts on the ground at contact j,
  positive in **compression** (downward on the ground)::

      F_j = preload_j + [gravity] * weight_j - k_j (u_dj - w_j) - c_j (du_dj/dt - dw_j/dt)

  where ``w_j``, ``dw_j/dt`` are the ground's displacement and velocity under the contact.
  The tire force on the vehicle DOF ``d_j`` (upward) is the dynamic part
  ``F_j - preload_j - [gravity] * weight_j``; the force on the bridge is ``-F_j`` upward,
  i.e. the generalized force ``Q_b = -sum_j phi(x_j) F_j``.
"""
