"""The fmpy-based co-simulation master.

* :mod:`~shockfmu.cosim.graph` -- dependency graph, Gauss-Seidel order, algebraic loops
* :mod:`~shockfmu.cosim.master` -- :class:`Master`: options, run and results
* :mod:`~shockfmu.cosim.plan` -- the compiled plan: FMI calls, consistency, loops, rollback
* :mod:`~shockfmu.cosim.schemes` -- explicit (Gauss-Seidel, Jacobi), implicit and adaptive steps
* :mod:`~shockfmu.cosim.newton` -- fixed-point and Newton iteration on ``g(z) = z``
* :mod:`~shockfmu.cosim.ledger` -- energy ledger of the absorbers and the power bonds
* :mod:`~shockfmu.cosim.results` -- :class:`Result`, CSV, summary, plots, progress bar
* :mod:`~shockfmu.cosim.iso2631` -- ISO 2631-1 Wk weighting

It knows no vehicle, absorber or road: the built-in scenario and ``shockfmu
cosim`` live one layer up, in :mod:`shockfmu.scenarios`.
"""

from shockfmu.cosim.graph import AlgebraicLoop, DependencyGraph
from shockfmu.cosim.master import Master
from shockfmu.cosim.results import Result, summarize, write_csv
from shockfmu.errors import CouplingError

__all__ = [
    "AlgebraicLoop",
    "CouplingError",
    "DependencyGraph",
    "Master",
    "Result",
    "summarize",
    "write_csv",
]
