"""Every absorber FMU gives the same outputs in fmpy, libcosim and the compiled C host.

Reference: the physics core stepped directly in Python with the same zero-order-hold
inputs. The three importers run the same bundled code, so agreement is to 1e-9 relative
(the spec); the core comparison checks the FMU wraps the physics faithfully.
"""

import math

import pytest

from shockfmu.fmu import hosts
from shockfmu.fmu.build import ensure_built
from shockfmu.physics import registry

ABSORBERS = ["rack_pinion", "mmr", "ball_screw_mmr", "viscous"]
OUTS = ["F", "P_load", "V_gen", "omega_gen", "E_harvested", "E_mech"]
STEP = 1e-3
N = 400


def bench_inputs(name):
    f, X, R = (0.25, 0.05, 1.0) if name == "rack_pinion" else (3.0, 0.005, 30.0)
    w = 2 * math.pi * f
    t = [k * STEP for k in range(N)]
    # R_load switches half-way, as a semi-active controller would.
    return {"x": [X * math.sin(w * s) for s in t], "v": [X * w * math.cos(w * s) for s in t],
            "R_load": [R if k < N // 2 else 3 * R for k in range(N)]}


@pytest.fixture(scope="module")
def fmus():
    return ensure_built(ABSORBERS)


def core_reference(name, inputs):
    core = registry.make(name)
    out = {k: [] for k in OUTS}
    idx = [v.name for v in core.OUTPUTS]
    for k in range(N):
        core.inputs[core.IN.x] = inputs["x"][k]
        core.inputs[core.IN.v] = inputs["v"][k]
        core.inputs[core.IN.R_load] = inputs["R_load"][k]
        assert core.step(k * STEP, STEP) is None
        for name_ in OUTS:
            out[name_].append(core.outputs[idx.index(name_)])
    return out


def assert_same(a, b, rtol, what):
    for k in OUTS:
        for i, (x, y) in enumerate(zip(a[k], b[k])):
            assert x == pytest.approx(y, rel=rtol, abs=1e-12 * (1 + abs(y))), (
                f"{what}: {k}[{i}] {x!r} != {y!r}")


@pytest.mark.parametrize("name", ABSORBERS)
def test_fmpy_libcosim_c_host_agree(name, fmus):
    inputs = bench_inputs(name)
    ref = core_reference(name, inputs)
    r_fmpy = hosts.run_fmpy(fmus[name], inputs, OUTS, STEP)
    assert_same(r_fmpy, ref, 1e-12, f"{name} fmpy vs core")
    r_cosim = hosts.run_libcosim(fmus[name], inputs, OUTS, STEP)
    assert_same(r_cosim, r_fmpy, 1e-9, f"{name} libcosim vs fmpy")
    # The C host starts with PATH=/usr/bin:/bin only (no LD_PRELOAD, no PYTHONHOME):
    # the FMU as a tool user drags it in.
    r_c = hosts.run_c_host(fmus[name], inputs, OUTS, STEP, bare=True)
    assert_same(r_c, r_fmpy, 1e-9, f"{name} C host vs fmpy")
    assert max(r_fmpy["E_mech"]) > 0
