"""``pwlinear.apply``: the written-out two- and three-state forms are the loop, bit for bit.

The compliant cores call :func:`~shockfmu.physics.pwlinear.apply` in every
substep, so its two- and three-state cases are written out. They must give
exactly what the general loop gives (the sums from 0.0, in the loop's order),
down to the sign of a zero, or a core's results would depend on its state
count. The loop below is the test's own (``P z + G b`` accumulated term by
term); equality is exact, not within a tolerance.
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


def generic_propagator(A, h):
    """The midpoint propagator through the general elimination (``solve_columns``)."""
    from shockfmu.physics.pwlinear import solve_columns

    n = len(A)
    L = [[(1.0 if i == j else 0.0) - 0.5 * h * A[i][j] for j in range(n)] for i in range(n)]
    rhs = ([[(1.0 if i == j else 0.0) + 0.5 * h * A[i][j] for i in range(n)] for j in range(n)]
           + [[h if i == j else 0.0 for i in range(n)] for j in range(n)])
    cols = solve_columns(L, rhs)
    return ([[cols[j][i] for j in range(n)] for i in range(n)],
            [[cols[n + j][i] for j in range(n)] for i in range(n)])


def test_the_three_state_propagator_is_the_general_elimination_bit_for_bit():
    # midpoint_propagator writes the 3 x 3 case out (an inductive rectifier builds one for
    # almost every step's event); pivot ties, zeros, stiff and singular matrices included.
    from shockfmu.physics.pwlinear import midpoint_propagator

    rng = random.Random(3)
    singular = 0
    for _ in range(20000):
        h = 10.0 ** rng.uniform(-7.0, -1.0)
        A = [[rng.choice([0.0, -0.0, 1.0, -1.0, 2.0 / h,
                          rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-3.0, 9.0)])
              for _ in range(3)] for _ in range(3)]
        if rng.random() < 0.2:
            A[1][0] = A[0][0]  # a tie for the pivot: the first row is kept
        try:
            want = generic_propagator(A, h)
        except ZeroDivisionError:
            singular += 1
            with pytest.raises(ZeroDivisionError, match="singular"):
                midpoint_propagator(A, h)
            continue
        got = midpoint_propagator(A, h)
        for mw, mg in zip(want, got):
            for rw, rg in zip(mw, mg):
                assert same(rw, rg) or all(math.isnan(x) and math.isnan(y)
                                           for x, y in zip(rw, rg)), (A, h, want, got)
    assert singular > 0  # the draw reaches the singular case (h A / 2 = I)
