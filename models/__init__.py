"""pythonfmu model classes of vbfmu: thin adapters over :mod:`vbfmu.physics`.

Each ``vbfmu_*.py`` module that defines a concrete model class is an FMU script; the
build step (:mod:`vbfmu.fmu`) bundles it with the helper modules and ``vbfmu.physics``
under a package name unique to the build.
"""
