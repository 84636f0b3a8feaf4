"""Error against run time: studies over a grid of configurations (``sphframe study``).

A study runs a scene over a grid of settings (resolution, kernel, integrator, time step, ...),
records for each run every error the scene reports against its reference together with the
wall time (compilation excluded) and the cost figures, and draws a work-precision diagram and
a convergence plot with fitted orders. Runs are cached by a hash of their resolved config and
the plugin versions, and execute in a process pool (one numba thread per worker) or on a
dask.distributed cluster.

Modules: :mod:`.grid` (sweeps, the grid, validation), :mod:`.execution` (one run; process pool
and dask backends), :mod:`.cache`, :mod:`.records` (the table, CSV/JSON/rich), :mod:`.plots`,
:mod:`.errors` (each scene's primary error), :mod:`.run` (``run_study``), :mod:`.cli` (the
subcommand), :mod:`.docs` (the study behind ``docs/studies.md``).
"""

from sphframe.study.grid import Sweep
from sphframe.study.records import StudyTable
from sphframe.study.run import StudyInterrupted, run_study

__all__ = ["run_study", "StudyTable", "Sweep", "StudyInterrupted"]
