"""Parameter sweeps of the registered scenarios (``wnc sweep``) on a Dask cluster.

A sweep is a grid over scenario parameters (:mod:`.grid`, :mod:`.params`); every point is the
same call as ``wnc sim`` (:func:`.task.run_point`), run on a ``distributed.LocalCluster`` or an
existing Dask scheduler (:mod:`.runner`), and its numeric metrics land in a zarr store that
xarray opens as a Dataset (:mod:`.store`), point by point, so an interrupted sweep resumes.
:mod:`.plot` draws its contour and line plots.

Importing this package is cheap: dask, xarray and zarr load in the modules that use them.
"""
