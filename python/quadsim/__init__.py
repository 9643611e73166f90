"""Python side of quadfmu: couple the FMUs through fmpy, run scenarios and missions.

- :mod:`quadsim.fmus` finds the packaged FMUs and reads their variables.
- :mod:`quadsim.runner` couples any set of FMUs by equal variable names (or explicit
  connections) and steps them with a Gauss-Seidel or Jacobi master, recording a table.
- :mod:`quadsim.demo` is the README's main command.
"""

from .runner import CoSimulation, Table, run  # noqa: F401
from .fmus import fmu_path  # noqa: F401
