"""Where runs happen: one run described (spec), the content-addressed cache, the Runner (worker processes or a
dask.distributed cluster, progress, resumable CSVs), grids of runs (sweep, repeat) and their text rendering."""
from calibration.run.cache import RunCache
from calibration.run.runner import CACHE_HELP, Runner, Runs, default_cache_dir
from calibration.run.spec import RunSpec, execute, grid_specs
from calibration.run.sweep import Repeats, Sweep, repeat, sweep

__all__ = ["RunCache", "CACHE_HELP", "Runner", "Runs", "default_cache_dir", "RunSpec", "execute", "grid_specs",
           "Repeats", "Sweep", "repeat", "sweep"]
