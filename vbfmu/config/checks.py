"""Cross-section checks that a single field cannot express (run after schema validation)."""

from __future__ import annotations

from ..errors import ConfigError


def check_experiment(exp) -> None:
    """Raise :class:`ConfigError` for inconsistent sections of ``exp``."""
    src = exp.source
    try:
        vehicle = exp.vehicle.build()
    except ValueError as exc:
        raise ConfigError(str(exc), src, "vehicle") from None
    names = set(vehicle.dofs) | {d + "_dot" for d in vehicle.dofs}
    for key in exp.vehicle.initial:
        if key not in names:
            allowed = ", ".join(sorted(names)) or "none (this vehicle has no DOFs)"
            raise ConfigError(f"unknown DOF; allowed: {allowed}", src, f"vehicle.initial.{key}")
    if exp.events.impulse is not None:
        cname = exp.events.impulse.contact
        contacts = [c.name for c in vehicle.contacts]
        if cname not in contacts:
            raise ConfigError(f"unknown contact {cname!r}; allowed: {contacts}", src,
                              "events.impulse.contact")
    if exp.bridge is not None:
        from ..physics.basis import BASES

        b = exp.bridge
        if (b.support, b.basis) not in BASES:
            allowed = sorted(n for s, n in BASES if s == b.support)
            raise ConfigError(f"basis {b.basis!r} not available for {b.support}; "
                              f"allowed: {allowed}", src, "bridge.basis")
        span = float(vehicle.offsets.max() - vehicle.offsets.min()) if vehicle.nc else 0.0
        if span >= b.L:
            raise ConfigError(f"vehicle length {span} m must be < bridge span L = {b.L} m",
                              src, "vehicle")
