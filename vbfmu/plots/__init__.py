"""Figures of a run: crossing snapshots (seed Figures 5-8), vehicle response, contact
forces, and a GIF animation of the crossing."""

from .crossing import (
    animate_crossing,
    plot_contacts,
    plot_deflection_snapshots,
    plot_run,
    plot_vehicle_response,
    snapshot_times,
)

__all__ = ["animate_crossing", "plot_contacts", "plot_deflection_snapshots", "plot_run",
           "plot_vehicle_response", "snapshot_times"]
