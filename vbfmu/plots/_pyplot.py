"""The one place the plotting modules get ``matplotlib.pyplot`` from.

Imported lazily (a run without figures never pays for matplotlib). The backend is not
chosen here: the command line sets ``MPLBACKEND=Agg`` (files only), and a library user
keeps whatever backend they have (a notebook's inline backend, a GUI).
"""

from __future__ import annotations


def pyplot():
    """``matplotlib.pyplot``, imported on first use."""
    import matplotlib.pyplot as plt

    return plt
