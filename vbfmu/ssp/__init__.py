"""The coupled system as an SSP 1.0 file (System Structure and Parameterization).

``export_ssp(EXP, "seed.ssp")`` writes the experiment's FMUs, their parameter values (SSV
parameter sets), units, every connection vbfmu's master makes (rates included) and the
default experiment with the master settings into one archive a generic FMI tool opens
(OMSimulator, FMPy's ``fmpy.ssp``); an impulse becomes an impulse source FMU connected to
the vehicle. ``run_ssp("seed.ssp")`` runs such an archive (vbfmu's own, or one another
tool wrote for the same FMUs) with vbfmu's master. See docs/ssp.md.

Modules
-------
``model``    the system as plain data
``ssd``      SystemStructure.ssd: write, parse
``ssv``      parameter sets: write, parse
``schema``   validation against the SSP 1.0 XSDs (vbfmu/schemas/ssp1.0)
``system``   a scenario's system: components, connectors, values, connections, step
``archive``  the zip, written atomically
``export``   ``export_ssp``
``read``     an archive read and checked against its FMUs
``plan``     what vbfmu's master runs for a system
``run``      ``run_ssp``
"""

from .export import default_backend, export_ssp
from .read import open_ssp
from .run import run_ssp

__all__ = ["default_backend", "export_ssp", "open_ssp", "run_ssp"]
