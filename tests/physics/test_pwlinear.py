"""``pwlinear``'s written-out forms are the plain loops, bit for bit.

The compliant cores call :func:`~shockfmu.physics.pwlinear.apply` in every
substep, so its two- and three-state cases are written out. They must give
exactly what the general loop gives (the sums from 0.0, in the loop's order),
down to the sign of a zero, or a core's results would depend on its state
count. The loop below is the test's own (``P z + G b`` accumulated term by
term); equality is exact, not within a tolerance. The same holds for the elimination
behind ``solve_columns`` and ``midpoint_propagator`` (its 3 x 3 case written out),
against the test's own loops.
"""

import math
import random

import pytest

from shockfmu.physics.pwlinear import apply


def loop(P, G, z, b):
    out = []
    for i in range(len(z)):
        acc = 0.0
        for k in range(len(z)):
            acc += P[i][k] * z[k] + G[i][k] * b[k]
        out.append(acc)
    return out


def same(a, b):
    return all(x == y and math.copysign(1.0, x) == math.copysign(1.0, y) for x, y in zip(a, b))


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_apply_is_the_loop_bit_for_bit(n):
    rng = random.Random(n)
    values = [0.0, -0.0, 1e-300, -1e300, 1.0, -1.0 / 3.0]
    for _ in range(2000):
        draw = (lambda: rng.choice(values)) if rng.random() < 0.3 else (
            lambda: rng.uniform(-1.0, 1.0) * 10.0 ** rng.randint(-8, 8))
        P = [[draw() for _ in range(n)] for _ in range(n)]
        G = [[draw() for _ in range(n)] for _ in range(n)]
        z = [draw() for _ in range(n)]
        b = [draw() for _ in range(n)]
        got, want = apply(P, G, z, b), loop(P, G, z, b)
        assert len(got) == n and same(got, want), (P, G, z, b, got, want)


def test_a_negative_zero_term_gives_a_positive_zero_as_the_loop_does():
    # every term -0.0: summed alone they stay -0.0, from 0.0 (as the loop) they are +0.0
    for n in (2, 3):
        M = [[-0.0] * n for _ in range(n)]
        out = apply(M, M, [1.0] * n, [1.0] * n)
        assert out == [0.0] * n and all(math.copysign(1.0, x) == 1.0 for x in out)


def loop_solve(A, columns):
    """The test's own elimination: partial pivoting, row operations and back substitution
    as loops over every entry (what ``pwlinear`` writes out must give these bits)."""
    n = len(A)
    width = n + len(columns)
    M = [list(A[i]) + [b[i] for b in columns] for i in range(n)]
    for c in range(n):
        piv, big = c, abs(M[c][c])
        for r in range(c + 1, n):
            if abs(M[r][c]) > big:
                piv, big = r, abs(M[r][c])
        if M[piv][c] == 0.0:
            raise ZeroDivisionError("singular")
        M[c], M[piv] = M[piv], M[c]
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            if f != 0.0:
                for k in range(c, width):
                    M[r][k] -= f * M[c][k]
    out = []
    for j in range(n, width):
        x = [0.0] * n
        for r in range(n - 1, -1, -1):
            acc = M[r][j]
            for k in range(r + 1, n):
                acc -= M[r][k] * x[k]
            x[r] = acc / M[r][r]
        out.append(x)
    return out


def loop_propagator(A, h):
    """The midpoint propagator through :func:`loop_solve`."""
    n = len(A)
    L = [[(1.0 if i == j else 0.0) - 0.5 * h * A[i][j] for j in range(n)] for i in range(n)]
    rhs = ([[(1.0 if i == j else 0.0) + 0.5 * h * A[i][j] for i in range(n)] for j in range(n)]
           + [[h if i == j else 0.0 for i in range(n)] for j in range(n)])
    cols = loop_solve(L, rhs)
    return ([[cols[j][i] for j in range(n)] for i in range(n)],
            [[cols[n + j][i] for j in range(n)] for i in range(n)])


def same_rows(want, got):
    return all(same(rw, rg) or all(math.isnan(x) and math.isnan(y) for x, y in zip(rw, rg))
               for rw, rg in zip(want, got))


@pytest.mark.parametrize("n", [3, 4])
def test_the_propagator_and_the_solver_are_the_loop_elimination_bit_for_bit(n):
    # midpoint_propagator writes the 3 x 3 case out (an inductive rectifier builds one for
    # almost every step's event); pivot ties, zeros, stiff and singular matrices included.
    from shockfmu.physics.pwlinear import midpoint_propagator, solve_columns

    rng = random.Random(3 + n)
    singular = 0
    for _ in range(20000 if n == 3 else 4000):
        h = 10.0 ** rng.uniform(-7.0, -1.0)
        A = [[rng.choice([0.0, -0.0, 1.0, -1.0, 2.0 / h,
                          rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-3.0, 9.0)])
              for _ in range(n)] for _ in range(n)]
        if rng.random() < 0.2:
            A[1][0] = A[0][0]  # a tie for the pivot: the first row is kept
        columns = [[rng.uniform(-1.0, 1.0) for _ in range(n)] for _ in range(2)]
        try:
            want = loop_propagator(A, h)
        except ZeroDivisionError:
            singular += 1
            with pytest.raises(ZeroDivisionError, match="singular"):
                midpoint_propagator(A, h)
            continue
        got = midpoint_propagator(A, h)
        for mw, mg in zip(want, got):
            assert same_rows(mw, mg), (A, h, want, got)
        try:
            want = loop_solve(A, columns)
        except ZeroDivisionError:
            with pytest.raises(ZeroDivisionError, match="singular"):
                solve_columns(A, columns)
            continue
        assert same_rows(want, solve_columns(A, columns)), (A, columns)
    assert singular > 0  # the draw reaches the singular case (h A / 2 = I)
