"""The nonlinear search ends where the loss has its minimum, not where its budget ran out.

Found: the README's worked example (``docs/examples/rack_pinion_bench.csv``, a 0.8 mm
backlash) gave "misses backlash (score 3.135)" with the extended model "backlash +
sensor_delay" on one machine and "score 2.592", "backlash" alone, on another (an AMD EPYC
whose numpy takes its AVX-512 loops; the same machine with ``NPY_DISABLE_CPU_FEATURES="X86_V4
AVX512_ICL AVX512_SPR"`` gave 3.135 again). The backlash fit's simplex search stopped on its
budget of 60 losses in a narrow valley, at B = 0.787 mm and training loss 4.6e-3 on the one
and at 0.795 mm, 2.5e-3 on the other; the valley's floor is at 0.798 mm, 2.05e-3. Where
the search stops on its budget depends on the last bit of every loss.

The test perturbs every loss of that fit by a relative 1e-12 (far below any difference of
rounding between two machines' vector maths, about 1e-16 a sum) and asks for the same end.
Before the simplex started again from its best point: seed 3 ended at loss 2.49e-3 against
4.62e-3 unperturbed (a factor 1.85); now every seed ends within 0.1 % of the unperturbed
fit (2.0499e-3 and 2.0516e-3), so 1 % separates the two outcomes with margin both ways.
"""

import math
import os
import zlib

import pytest

from shockfmu.identify import fit as fit_mod
from shockfmu.identify.data import load
from shockfmu.identify.fit import PENALTY, evaluate, model_param_count, train_masks
from shockfmu.identify.models import Context, Model
from shockfmu.identify.rank import baseline_model

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLE = os.path.join(ROOT, "docs", "examples", "rack_pinion_bench.csv")


class _Scaled:
    """A solution whose loss is scaled by ``k`` (everything else as it is)."""

    def __init__(self, sol, k):
        self._sol, self._k = sol, k

    def __getattr__(self, name):
        return getattr(self._sol, name)

    @property
    def loss(self):
        return self._sol.loss * self._k


def _backlash_fit():
    """The ranking's backlash fit of the README example: its arguments."""
    records = load([EXAMPLE])
    ctx = Context(records, dict(records[0].meta))
    base = evaluate(baseline_model("rack_pinion", ctx), records)
    ctx.base = dict(base.fit.parameters)
    ctx.base.update(base.theta)
    model = Model("rack_pinion", ("backlash",), ctx)
    names = {p.name for p in model.params()}
    k = model_param_count(model) - model_param_count(base.fit.model)
    args = (model, records, train_masks(records),
            {n: v for n, v in base.theta.items() if n in names})
    return args, {"reference": (base.fit.model, base.theta),
                  "gate": min(0.995, math.exp(-k * PENALTY))}


def test_a_last_bit_of_the_loss_does_not_move_the_fit(monkeypatch):
    args, kw = _backlash_fit()
    solve = fit_mod.solve
    plain = fit_mod.fit(*args, **kw)
    for seed in (1, 2, 3):
        def perturbed(model, records, th, masks, *a, seed=seed, **k):
            h = zlib.crc32(repr((seed, sorted(th.items()))).encode()) / 2**32 - 0.5
            return _Scaled(solve(model, records, th, masks, *a, **k), 1.0 + 1e-12 * h)

        monkeypatch.setattr(fit_mod, "solve", perturbed)
        got = fit_mod.fit(*args, **kw)
        monkeypatch.setattr(fit_mod, "solve", solve)
        loss = solve(args[0], args[1], got.theta, args[2]).loss
        assert loss == pytest.approx(plain.loss, rel=0.01), (seed, got.theta, plain.theta)
        assert got.theta["B"] == pytest.approx(plain.theta["B"], rel=0.005), seed
