"""Studies: many runs over axes of experiment keys, on Dask, into one resumable table.

Modules
-------
``spec``     the ``study:`` section turned into runs (axes checked against the experiment,
             combined, every run keyed by a hash of what it computes)
``runner``   the one adapter to the rest of vbfmu: one run -> one row
``engine``   batches of runs as Dask tasks (LocalCluster or a remote scheduler) or in
             this process; failures isolated; progress; resume
``table``    the Parquet table and the partial progress a resume reads
``outputs``  ``summary.json`` (statistics against the speed), the figures
``plots``    DAF against speed with the 5-95 % band, heat map of a two-axis grid

See docs/study.md.
"""

__all__ = ["StudyResult", "StudySpec", "build_spec", "run_study"]


def __getattr__(name):  # lazy: the engine imports dask, the spec does not need it
    if name in ("StudyResult", "run_study"):
        from . import engine

        return getattr(engine, name)
    if name in ("StudySpec", "build_spec"):
        from . import spec

        return getattr(spec, name)
    raise AttributeError(name)
