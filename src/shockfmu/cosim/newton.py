"""Fixed-point and Newton iteration on ``g(z) = z``, shared by loop solving and implicit coupling.

Symbols
-------
z : the unknowns (input values of torn connections, or every connected input)
g(z) : what the sources give for those inputs after one evaluation with ``z``
r = g(z) - z : the residual; ``J = I - dg/dz`` its Jacobian (up to sign)

The functions here know nothing of FMUs: an evaluation is a callable.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["FD_STEP", "FIXED_POINT_MAX_ITER", "LOOP_MIN_DAMPING", "RENEW_JACOBIAN",
           "converged", "fd_jacobian", "max_abs", "newton_delta", "solve_fixed_point"]

FD_STEP = 1e-7
"""Relative forward-difference step of :func:`fd_jacobian` (floor 1 on ``|z_j|``): about
the square root of the double precision, the usual balance of truncation and rounding."""

FIXED_POINT_MAX_ITER = 30
"""Fixed-point iterations an algebraic-loop solve tries before Newton (fewer when the
observed contraction says Newton is cheaper)."""

LOOP_MIN_DAMPING = 1e-3
"""Smallest step fraction of the loop solver's backtracking line search (halving from 1)."""

RENEW_JACOBIAN = 0.1
"""A kept Jacobian whose Newton step does not cut the residual below this fraction of the
previous one is computed again at the next iteration."""


def fd_jacobian(evaluate, z, g):
    """``I - dg/dz`` by forward differences.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(zp, j)`` returns ``g`` at ``zp``, which is ``z`` moved in
        component ``j`` only.
    z : numpy.ndarray
        The point [input units].
    g : numpy.ndarray
        ``g(z)`` [input units].

    Returns
    -------
    numpy.ndarray
        The ``n x n`` matrix ``I - dg/dz`` [-].
    """
    n = len(z)
    jac = np.eye(n)
    for j in range(n):
        dz = FD_STEP * (1.0 + abs(z[j]))
        zp = z.copy()
        zp[j] += dz
        jac[:, j] -= (evaluate(zp, j) - g) / dz
    return jac


def max_abs(r):
    """Largest ``|r_i|``.

    Parameters
    ----------
    r : numpy.ndarray
        Residuals [input units].

    Returns
    -------
    float
        The largest magnitude [input units]; 0 for no unknowns, ``inf`` when
        not finite.
    """
    m = float(np.max(np.abs(r))) if len(r) else 0.0
    return m if math.isfinite(m) else math.inf


def converged(z, r, tol):
    """Whether every residual is finite and within ``tol`` relative to its unknown (floor 1).

    Parameters
    ----------
    z : numpy.ndarray
        Unknowns [input units].
    r : numpy.ndarray
        Residuals ``g(z) - z`` [input units].
    tol : float
        Relative tolerance [-].

    Returns
    -------
    bool
    """
    return bool(np.all(np.isfinite(r)) and np.all(np.abs(r) <= tol * (1.0 + np.abs(z))))


def newton_delta(jac, r):
    """The Newton step ``jac^-1 r`` of ``g(z) = z``.

    Parameters
    ----------
    jac : numpy.ndarray
        ``I - dg/dz`` [-].
    r : numpy.ndarray
        Residual ``g(z) - z`` [input units].

    Returns
    -------
    numpy.ndarray or None
        The step [input units], or ``None`` when ``jac`` is singular or the
        step not finite.
    """
    try:
        delta = np.linalg.solve(jac, r)
    except np.linalg.LinAlgError:
        return None
    return delta if np.all(np.isfinite(delta)) else None


def solve_fixed_point(evaluate, z, tol, max_newton, jacobian=None, stats=None):
    """Solve ``z = g(z)``: fixed-point iteration, then damped Newton.

    Fixed-point iteration first (at most :data:`FIXED_POINT_MAX_ITER`
    iterations, fewer when the observed contraction rate says a Newton step
    of about ``len(z) + 2`` evaluations is cheaper, none when ``jacobian`` is
    given); then Newton on ``r = g(z) - z`` with a forward-difference
    Jacobian and a backtracking line search.  A Jacobian passed in (kept from
    the last solve) gives the first Newton step; a Jacobian is renewed when
    its step does not cut the residual below :data:`RENEW_JACOBIAN` of the
    last one.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(z)`` returns ``g(z)``; the last call leaves the system at
        the returned iterate.
    z : numpy.ndarray
        Starting point [input units].
    tol : float
        Relative tolerance of :func:`converged` [-].
    max_newton : int
        Newton iterations allowed.
    jacobian : numpy.ndarray, optional
        The Jacobian kept from an earlier solve [-].
    stats : dict, optional
        Counters ``fixed_point_iterations``, ``newton_iterations`` and
        ``jacobians`` to add to.

    Returns
    -------
    tuple
        ``(ok, z, r, jacobian, fixed_point_iterations, newton_iterations)``:
        whether it converged, the last iterate and residual [input units],
        and the Jacobian to keep (``None`` when Newton was not needed).
    """
    stats = stats if stats is not None else {}
    for key in ("fixed_point_iterations", "newton_iterations", "jacobians"):
        stats.setdefault(key, 0)
    g = evaluate(z)
    r = g - z
    fp = 0
    if jacobian is None:
        norm_prev = max_abs(r)
        while not converged(z, r, tol) and fp < FIXED_POINT_MAX_ITER and math.isfinite(norm_prev):
            zn = g
            gn = evaluate(zn)
            rn = gn - zn
            fp += 1
            stats["fixed_point_iterations"] += 1
            nn = max_abs(rn)
            if not nn < norm_prev:  # diverging: Newton from the better point
                g = evaluate(z)
                break
            z, g, r = zn, gn, rn
            if converged(z, r, tol):
                break
            rate = nn / norm_prev if norm_prev > 0 else 0.0
            target = tol * (1.0 + float(np.max(np.abs(z))))
            if rate > 0 and math.log(target / nn) / math.log(rate) > len(z) + 2:
                break
            norm_prev = nn
    nw = 0
    fresh = jacobian is None
    while not converged(z, r, tol) and nw < max_newton:
        nw += 1
        stats["newton_iterations"] += 1
        if fresh or jacobian is None:
            jacobian = fd_jacobian(lambda zp, _j: evaluate(zp), z, g)
            stats["jacobians"] += 1
        delta = newton_delta(jacobian, r)
        if delta is None:
            if fresh:
                break
            fresh = True
            continue
        lam, norm0 = 1.0, max_abs(r)
        while True:
            zn = z + lam * delta
            gn = evaluate(zn)
            rn = gn - zn
            nn = max_abs(rn)
            if nn < norm0 or lam < LOOP_MIN_DAMPING:
                break
            lam *= 0.5
        fresh = not nn < RENEW_JACOBIAN * norm0
        z, g, r = zn, gn, rn
    ok = converged(z, r, tol)
    return ok, z, r, (jacobian if ok else None), fp, nw
