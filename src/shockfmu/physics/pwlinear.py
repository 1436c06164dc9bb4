"""Small dense linear algebra and the implicit-midpoint propagator (standard library only).

The absorber models are linear between contact/clutch events: in each mode
``dz/dt = A z + b`` with ``A`` constant and ``b`` constant over a step (inputs
are held). The implicit midpoint rule

    (I - h A / 2) z1 = (I + h A / 2) z0 + h b

is A-stable, second order, and preserves quadratic energy balances exactly
at the discrete level: with ``z_mid = (z0 + z1) / 2``, the change of any
quadratic storage equals ``h`` times its rate at ``z_mid``. Powers evaluated
at ``z_mid`` therefore close the absorber's energy ledger to rounding, which
the tests check. The propagator ``z1 = P z0 + G b`` is cached per mode and
step so that a step costs two small matrix-vector products.
"""


#: Events (mode changes) located within one internal substep before the rest of the
#: substep is taken in the current mode. A state that keeps switching faster than
#: that sits on the switching surface (a chattering contact or clutch); taking the
#: remainder unlocated, as a fixed-step method without event location does, keeps
#: the step (and the co-simulation) going, where refusing it would stop a run for
#: a local error no larger than one substep's. Every core with located events uses it.
MAX_EVENTS = 8


def solve_columns(A, columns):
    """Solve ``A x = b`` for every ``b`` of ``columns`` with one elimination.

    Partial pivoting (the first row of largest magnitude), the row operations
    and the back substitution are those of a single right-hand side, in the
    same order, so each solution is the one of that column alone.

    Parameters
    ----------
    A : list of list of float
        Square matrix, row by row [any unit].
    columns : list of list of float
        Right-hand sides [any unit].

    Returns
    -------
    list of list of float
        One solution per right-hand side [unit of b / unit of A].

    Raises
    ------
    ZeroDivisionError
        When ``A`` is singular.

    Examples
    --------
    >>> solve_columns([[2.0, 0.0], [0.0, 4.0]], [[2.0, 2.0], [0.0, 8.0]])
    [[1.0, 0.5], [0.0, 2.0]]
    """
    n = len(A)
    width = n + len(columns)
    M = [list(A[i]) + [b[i] for b in columns] for i in range(n)]
    _eliminate(M, n)
    out = []
    for j in range(n, width):
        x = [0.0] * n
        for r in range(n - 1, -1, -1):
            Mr = M[r]
            acc = Mr[j]
            for k in range(r + 1, n):
                acc -= Mr[k] * x[k]
            x[r] = acc / Mr[r]
        out.append(x)
    return out


def _eliminate(M, n):
    """Forward elimination of the augmented rows ``M`` (``n`` unknowns), in place.

    The pivot of each column is the first row of largest magnitude; a row whose
    factor is 0 is left as it is. Entries left of the pivot column are not updated
    (they are never read again).
    """
    for c in range(n):
        piv, big = c, abs(M[c][c])
        for r in range(c + 1, n):
            a = abs(M[r][c])
            if a > big:
                piv, big = r, a
        if M[piv][c] == 0.0:
            raise ZeroDivisionError("singular matrix in the implicit step")
        M[c], M[piv] = M[piv], M[c]
        pc = M[c]
        d = pc[c]
        tail = pc[c:]
        for r in range(c + 1, n):
            Mr = M[r]
            f = Mr[c] / d
            if f != 0.0:
                M[r] = Mr[:c] + [x - f * y for x, y in zip(Mr[c:], tail)]


def midpoint_propagator(A, h):
    """Matrices ``P, G`` of the implicit midpoint step ``z1 = P z0 + G b``.

    Parameters
    ----------
    A : list of lists
        Mode matrix (n x n).
    h : float
        Step [s].

    Returns
    -------
    P, G : list of lists
        ``P = (I - hA/2)^-1 (I + hA/2)``, ``G = h (I - hA/2)^-1``.
    """
    n = len(A)
    if n == 3:
        return _midpoint3(A, h)
    Lm = [[(1.0 if i == j else 0.0) - 0.5 * h * A[i][j] for j in range(n)] for i in range(n)]
    # The columns of I + hA/2 and of h I, solved with one elimination of Lm.
    rhs = ([[(1.0 if i == j else 0.0) + 0.5 * h * A[i][j] for i in range(n)] for j in range(n)]
           + [[h if i == j else 0.0 for i in range(n)] for j in range(n)])
    cols = solve_columns(Lm, rhs)
    P = [[cols[j][i] for j in range(n)] for i in range(n)]
    G = [[cols[n + j][i] for j in range(n)] for i in range(n)]
    return P, G


def _midpoint3(A, h):
    """:func:`midpoint_propagator` of a 3 x 3 ``A``, bit for bit: the same elimination
    (:func:`_eliminate`), the back substitution and the rows written out for three states.

    A rectifier with an inductance meets an event (a clutch taking up) in almost every
    step, and each event's part of a step needs a propagator of its own: with the
    generic loops such a core took 52.5 us per 1 ms sample, written out 34.6 us.
    """
    hh = 0.5 * h
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A
    # Rows of [I - hA/2 | I + hA/2 | h I] (the operations of the generic version).
    M = [[1.0 - hh * a00, 0.0 - hh * a01, 0.0 - hh * a02,
          1.0 + hh * a00, 0.0 + hh * a01, 0.0 + hh * a02, h, 0.0, 0.0],
         [0.0 - hh * a10, 1.0 - hh * a11, 0.0 - hh * a12,
          0.0 + hh * a10, 1.0 + hh * a11, 0.0 + hh * a12, 0.0, h, 0.0],
         [0.0 - hh * a20, 0.0 - hh * a21, 1.0 - hh * a22,
          0.0 + hh * a20, 0.0 + hh * a21, 1.0 + hh * a22, 0.0, 0.0, h]]
    _eliminate(M, 3)
    (m00, m01, m02, *r0), (_, m11, m12, *r1), (_, _, m22, *r2) = M
    P = [[0.0] * 3 for _ in range(3)]
    G = [[0.0] * 3 for _ in range(3)]
    for j in range(6):
        x2 = r2[j] / m22
        x1 = (r1[j] - m12 * x2) / m11
        x0 = (r0[j] - m01 * x1 - m02 * x2) / m00
        target, col = (P, j) if j < 3 else (G, j - 3)
        target[0][col], target[1][col], target[2][col] = x0, x1, x2
    return P, G


def _solve2(L00, L01, L10, L11, b0, b1):
    """:func:`solve_columns` for a 2 x 2 system and one column, with the same pivoting and
    operation order."""
    if abs(L10) > abs(L00):  # solve_columns keeps the first row on a tie
        p0, p1, pb, q0, q1, qb = L10, L11, b1, L00, L01, b0
    else:
        p0, p1, pb, q0, q1, qb = L00, L01, b0, L10, L11, b1
    if p0 == 0.0:
        raise ZeroDivisionError("singular matrix in the implicit step")
    f = q0 / p0
    if f != 0.0:
        q1 -= f * p1
        qb -= f * pb
    if q1 == 0.0:
        raise ZeroDivisionError("singular matrix in the implicit step")
    x1 = qb / q1
    return (pb - p1 * x1) / p0, x1


def midpoint_propagator2(a00, a01, a10, a11, h):
    """:func:`midpoint_propagator` of ``A = [[a00, a01], [a10, a11]]`` as eight floats.

    The same floating-point operations as the list version, so the result is
    bit-for-bit identical to ``midpoint_propagator(A, h)``, and to the upper
    left block of a 3 x 3 ``A`` whose third state is decoupled (zero third row
    and column), the form of the rectifier's model with ``L = 0``. Without
    lists and a generic elimination it is cheap enough to build a propagator
    for every event segment instead of caching it.

    Parameters
    ----------
    a00, a01, a10, a11 : float
        Entries of the system matrix ``A`` [1/s].
    h : float
        Step [s].

    Returns
    -------
    tuple of float
        ``(P00, P01, P10, P11, G00, G01, G10, G11)``: state propagator [-] and input
        propagator [s].

    Examples
    --------
    >>> P, G = midpoint_propagator([[0.0, -1.0], [4.0, -2.0]], 0.1)
    >>> midpoint_propagator2(0.0, -1.0, 4.0, -2.0, 0.1) == (*P[0], *P[1], *G[0], *G[1])
    True
    """
    hh = 0.5 * h
    L00 = 1.0 - hh * a00
    L01 = 0.0 - hh * a01
    L10 = 0.0 - hh * a10
    L11 = 1.0 - hh * a11
    P00, P10 = _solve2(L00, L01, L10, L11, 1.0 + hh * a00, 0.0 + hh * a10)
    P01, P11 = _solve2(L00, L01, L10, L11, 0.0 + hh * a01, 1.0 + hh * a11)
    G00, G10 = _solve2(L00, L01, L10, L11, h, 0.0)
    G01, G11 = _solve2(L00, L01, L10, L11, 0.0, h)
    return P00, P01, P10, P11, G00, G01, G10, G11


def apply(P, G, z, b):
    """``P z + G b`` for small lists.

    Parameters
    ----------
    P : list of list of float
        State propagator [-].
    G : list of list of float
        Input propagator [s].
    z : list of float
        State [state units].
    b : list of float
        Input (constant over the step) [state units / s].

    Returns
    -------
    list of float
        The state after the step [state units].
    """
    n = len(z)
    # The cores' two and three states, written out (the hot path of every compliant
    # substep); the sums in the loop's order, from 0.0, so the result is the loop's.
    if n == 2:
        (p0, p1), (q0, q1) = P
        (g0, g1), (k0, k1) = G
        z0, z1 = z
        b0, b1 = b
        return [0.0 + (p0 * z0 + g0 * b0) + (p1 * z1 + g1 * b1),
                0.0 + (q0 * z0 + k0 * b0) + (q1 * z1 + k1 * b1)]
    if n == 3:
        (p0, p1, p2), (q0, q1, q2), (r0, r1, r2) = P
        (g0, g1, g2), (k0, k1, k2), (m0, m1, m2) = G
        z0, z1, z2 = z
        b0, b1, b2 = b
        return [0.0 + (p0 * z0 + g0 * b0) + (p1 * z1 + g1 * b1) + (p2 * z2 + g2 * b2),
                0.0 + (q0 * z0 + k0 * b0) + (q1 * z1 + k1 * b1) + (q2 * z2 + k2 * b2),
                0.0 + (r0 * z0 + m0 * b0) + (r1 * z1 + m1 * b1) + (r2 * z2 + m2 * b2)]
    out = [0.0] * n
    for i in range(n):
        Pi = P[i]
        Gi = G[i]
        acc = 0.0
        for k in range(n):
            acc += Pi[k] * z[k] + Gi[k] * b[k]
        out[i] = acc
    return out


class PropagatorCache:
    """Per-instance cache of midpoint propagators keyed by ``(mode, h, R)``.

    Bounded so that a controller sweeping ``R_load`` cannot grow it without
    limit; per instance (never module level) so two FMU instances share nothing.
    """

    def __init__(self, maxsize=64):
        self.maxsize = maxsize
        self.data = {}

    def get(self, key, build, *args):
        """Cached value for ``key``, built with ``build(*args)`` on a miss.

        Parameters
        ----------
        key : hashable
            What the value was built from (step, mode, parameters).
        build : callable
            ``build(*args)`` makes the value on a miss.
        *args : object
            Arguments of ``build`` (a bound method and its arguments build no
            closure on the hot path).

        Returns
        -------
        object
            The cached or newly built value.
        """
        val = self.data.get(key)
        if val is None:
            val = build(*args)
            self.put(key, val)
        return val

    def find(self, key):
        """Cached value for ``key`` or ``None`` (no closure to build on the hot path).

        Parameters
        ----------
        key : hashable
            What the value was built from.

        Returns
        -------
        object or None
            The cached value, ``None`` on a miss.
        """
        return self.data.get(key)

    def put(self, key, val):
        """Store ``val`` under ``key``, dropping the oldest entry when full.

        Parameters
        ----------
        key : hashable
            What the value was built from.
        val : object
            The value to keep.
        """
        if len(self.data) >= self.maxsize:
            self.data.pop(next(iter(self.data)))
        self.data[key] = val
