"""The coupling schemes: each steps a compiled :class:`~shockfmu.cosim.plan.Plan`.

* :mod:`~shockfmu.cosim.schemes.explicit` -- Gauss-Seidel and Jacobi, fixed step
* :mod:`~shockfmu.cosim.schemes.implicit` -- end-of-step inputs by Newton with rollback
* :mod:`~shockfmu.cosim.schemes.adaptive` -- variable step from an error estimate
"""
