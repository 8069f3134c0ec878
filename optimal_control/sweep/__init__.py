"""Design sweeps, trajectory datasets and multi-start planning on Dask (``docs/sweep.md``).

>>> from optimal_control.sweep import run_sweep          # doctest: +SKIP
>>> result = run_sweep("hexa.toml")                      # an embedded LocalCluster
>>> result.rows().to_pandas()                            # one row per variant

Modules, one concept each: :mod:`.spec` (the spec file, checked), :mod:`.expressions` (the
arithmetic of ``set`` values), :mod:`.address` (paths into the vehicle's URDF, extension and
sidecar; variants written from the base), :mod:`.tasks` (what a worker does for one variant),
:mod:`.runner` (Dask: the cluster, submission, fault tolerance, progress), :mod:`.store` (the
Parquet rows), :mod:`.run` (:func:`run_sweep`: all of it, resumable), :mod:`.multistart`
(``mavpin plan --starts K``) and :mod:`.figure` (the summary figure).
"""
from .address import AddressError, BaseVehicle, parse_path
from .run import SweepInterrupted, SweepResult, run_sweep
from .runner import Cluster, ClusterError, Progress
from .spec import Spec, SpecError, load_spec
from .store import StoreError, read_rows

__all__ = ["run_sweep", "load_spec", "read_rows", "Spec", "SpecError", "SweepResult", "SweepInterrupted",
           "StoreError", "Cluster", "ClusterError", "Progress", "BaseVehicle", "AddressError", "parse_path"]
