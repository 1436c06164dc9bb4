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
