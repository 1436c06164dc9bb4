"""Every shipped system file gives the same co-simulation in libcosim and in shockfmu's master.

Each ``ssp/*.ssd`` is loaded by libcosim (``CosimExecution.from_ssp_file``, its
fixed-step algorithm at the file's ``osp:FixedStepAlgorithm`` step) and read by
:func:`shockfmu.ssp.ssd.read_ssd` for the master; both run ``T_END`` seconds
and every connected signal (both ends of every connection) is compared at
every communication point ``t_k = k h``, ``k = 0 .. n``.

libcosim's fixed-step scheme, as measured here
-----------------------------------------------
Jacobi with zero-order hold: every unit steps ``t_k -> t_k + h`` with the
inputs transferred from the outputs at ``t_k``, then the new outputs are
transferred.  An output is read once, right after the unit's ``fmi2DoStep``,
and never again at ``t_{k+1}``: an output with *direct feed-through* (the
absorbers' force ``F(x, v)``, the skyhook controller's ``R_load``) keeps the
value computed with the inputs held over the step, so it lags its inputs by
one step (libcosim: ``absorber.F(t_1) = F(x(t_0), v(t_0)) = 0`` for a car at
rest).  shockfmu's master, ``Master(system, "jacobi", extrapolation=0)``, does
the same step phase but then makes feed-through outputs consistent at
``t_{k+1}`` (step phase 2 of :mod:`shockfmu.cosim.master`): it sets the new
inputs and reads those outputs again.  So the claim "libcosim = the master's
Jacobi with zero-order hold" holds only for systems in which no connected
output depends directly on a connected input (the bench files, where the
two agree to 4e-15); measured over 1 s at the 1 ms step shipped before, the other files differ by 0.08
(viscous) to 1.2 (full car) in the scaled difference defined below
(:func:`test_master_reevaluates_feedthrough_where_libcosim_holds`).

To compare the same scheme, :func:`test_libcosim_and_master_agree` runs the
master with ``feedthrough=False`` (the FMUs themselves are unchanged): it then
reads every output only after the step, as libcosim does.  The remaining difference is rounding: libcosim
counts time in integer nanoseconds, so ``t_k`` as the FMUs see it differs in
the last bits from the master's ``t0 + k h`` (road heights differ by 1e-16 m).
Measured largest scaled difference: 7e-12 (skyhook system, whose switching
controller amplifies it), 9e-13 (rack-pinion, backlash), 1e-13 or less for
the others.

Tolerance: relative 1e-6 with an absolute floor of 1e-6 of the signal's peak
over the run, ``|a - b| <= 1e-6 (|b| + max|b|)``.  Why the floor: the
rounding differences above are carried by the state of the FMUs, so their
size is set by the signal's scale, not by its value at the instant; where a
signal crosses zero (suspension travel, velocity, force) a purely relative
test would demand agreement of values that are themselves rounding noise.

Inputs are read differently by the two hosts: libcosim's observer reads an
input from the FMU after the step, i.e. the value it held over
``(t_{k-1}, t_k]``, while the master's result gives an input at ``t_k`` as the
connection applied to the source at ``t_k`` (the value held over the next
step).  The master's input series is therefore shifted by one step before the
comparison (at ``t_0`` both are the initial transfer).
"""

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from shockfmu.cosim import graph
from shockfmu.cosim.master import Master
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.ssd import read_ssd

SSP_DIR = Path(__file__).resolve().parents[2] / "ssp"
SSD_FILES = sorted(SSP_DIR.glob("*.ssd"))
T_END = 0.25  # [s]: the road's first bumps (10000 steps at the rectifier systems' 25 us)
RTOL = 1e-6
#: Smallest disagreement, as a fraction of the peak, that counts as a different scheme.
DIFFERENT = 1e-3

LIBCOSIM_SCRIPT = textwrap.dedent('''\
    import json, sys
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    path, n, wanted = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
    ex = CosimExecution.from_ssp_file(path)
    series = CosimObserver.create_time_series(buffer_size=n + 10)
    assert ex.add_observer(series), "cannot add the observer"
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {}
    for comp, var in wanted:
        i = index[comp]
        refs[(comp, var)] = (i, next(v.reference for v in ex.slave_variables(i)
                                     if v.name.decode() == var))
        assert series.start_time_series(*refs[(comp, var)], CosimVariableType.REAL)
    assert ex.step(n), "libcosim step failed"
    out = {}
    for (comp, var), (i, ref) in refs.items():
        # libcosimpy 0.0.6 trims the sample arrays by the number of step numbers
        # equal to 0, so the initial sample (step 0) is read on its own.
        t0, s0, v0 = series.time_series_real_samples(i, ref, 0, 2)
        t, s, v = series.time_series_real_samples(i, ref, 1, n)
        out[comp + "." + var] = {"t_ns": t0[:1] + t, "step": s0[:1] + s, "value": v0[:1] + v}
    print("RESULT " + json.dumps(out))
''')


@pytest.fixture(scope="module", autouse=True)
def registry_fmus():
    """The shipped system files reference ``../fmus/<name>.fmu``: build them all."""
    return ensure_built()


def connected_signals(system):
    """``(component, variable)`` of both ends of every connection, each once, in file order."""
    out = []
    for c in system.connections:
        for end in ((c.start_element, c.start_connector), (c.end_element, c.end_connector)):
            if end not in out:
                out.append(end)
    return out


def connection_ends(system):
    """Names ``"component.input"`` of the connection ends."""
    return {f"{c.end_element}.{c.end_connector}" for c in system.connections}


def run_libcosim(ssd_path, n_steps, wanted, step):
    """Run a system file ``n_steps`` steps in libcosim, in its own process.

    A crash in libcosim or in an FMU it hosts must not take pytest down, and
    the FMUs get a Python interpreter of their own.

    Parameters
    ----------
    ssd_path : path-like
        The ``.ssd`` file, loaded with ``CosimExecution.from_ssp_file``.
    n_steps : int
        Macro steps to take.
    wanted : list of (str, str)
        ``(component, variable)`` of the Real variables to observe.
    step : float
        The file's step [s]; the samples' time points are checked against it.

    Returns
    -------
    dict of str to ndarray
        ``"component.variable"`` -> ``n_steps + 1`` values, at ``t_0 .. t_n``.
    """
    proc = subprocess.run(
        [sys.executable, "-c", LIBCOSIM_SCRIPT, str(ssd_path), str(n_steps),
         json.dumps([list(w) for w in wanted])],
        capture_output=True, text=True, timeout=300)
    line = next((x for x in proc.stdout.splitlines() if x.startswith("RESULT ")), None)
    assert proc.returncode == 0 and line, (
        f"libcosim failed on {ssd_path} (rc {proc.returncode}):\n{proc.stdout[-2000:]}\n"
        f"{proc.stderr[-4000:]}")
    raw = json.loads(line[len("RESULT "):])
    step_ns = round(step * 1e9)
    for name, d in raw.items():
        assert d["step"] == list(range(n_steps + 1)), f"{name}: libcosim steps {d['step'][:5]}..."
        assert d["t_ns"] == [k * step_ns for k in range(n_steps + 1)], f"{name}: libcosim times"
    return {name: np.asarray(d["value"], dtype=float) for name, d in raw.items()}


def scaled_difference(got, ref):
    """``max_k |got_k - ref_k| / (|ref_k| + max|ref|)``: relative, floored at the peak.

    Returns 0 for two identical all-zero signals.
    """
    got, ref = np.asarray(got, dtype=float), np.asarray(ref, dtype=float)
    assert got.shape == ref.shape, f"{got.shape} != {ref.shape}"
    peak = float(np.max(np.abs(ref))) if ref.size else 0.0
    diff = np.abs(got - ref)
    if peak == 0.0:
        return 0.0 if not np.any(diff) else math.inf
    return float(np.max(diff / (np.abs(ref) + peak)))


def master_as_libcosim_reads(result, system, signals):
    """The master's series of ``signals`` aligned with what libcosim's observer reads.

    Outputs as they are; inputs shifted by one step (see the module docstring).
    """
    ends = connection_ends(system)
    out = {}
    for comp, var in signals:
        name = f"{comp}.{var}"
        s = np.asarray(result[name], dtype=float)
        out[name] = np.concatenate([s[:1], s[:-1]]) if name in ends else s
    return out


def compare(system, result, libcosim):
    """Per signal: :func:`scaled_difference` of libcosim against the master."""
    master = master_as_libcosim_reads(result, system, connected_signals(system))
    return {name: scaled_difference(libcosim[name], master[name]) for name in master}


def has_coupled_feedthrough(system):
    """Whether a connected output depends directly on a connected input of the same unit."""
    fed = {}
    for c in system.connections:
        fed.setdefault(c.end_element, set()).add(c.end_connector)
    for c in system.connections:
        iface = graph.read_interface(system.component(c.start_element))
        if iface.feedthrough.get(c.start_connector, frozenset()) & fed.get(c.start_element, set()):
            return True
    return False


_libcosim_runs = {}


@pytest.fixture(params=SSD_FILES, ids=lambda p: p.stem)
def case(request):
    """``(path, system, n_steps, libcosim values)`` of one system file (libcosim run once)."""
    path = request.param
    system = read_ssd(path)
    assert system.step_size, f"{path.name}: no fixed step in the file"
    n = round(T_END / system.step_size)
    assert math.isclose(n * system.step_size, T_END), f"{path.name}: {T_END} s is not k h"
    if path not in _libcosim_runs:
        _libcosim_runs[path] = run_libcosim(path, n, connected_signals(system), system.step_size)
    return path, system, n, _libcosim_runs[path]


def run_master(system, n, feedthrough=True):
    h = system.step_size
    result = Master(system, "jacobi", step=h, extrapolation=0,
                    feedthrough=feedthrough).run(n * h, progress=False)
    assert len(result.time) == n + 1
    np.testing.assert_allclose(result.time, system.start_time + h * np.arange(n + 1),
                               rtol=0, atol=1e-12)
    return result


def test_libcosim_and_master_agree(case):
    path, system, n, libcosim = case
    result = run_master(system, n, feedthrough=False)
    diffs = compare(system, result, libcosim)
    bad = {k: f"{v:.3g}" for k, v in diffs.items() if not v < RTOL}
    assert not bad, f"{path.name}: libcosim vs master (Jacobi, ZOH), scaled difference {bad}"
    # the run exercised the dynamics: every signal but a constant load's resistance varies
    constant = {c.name for c in system.components if Path(c.source).stem == "load_constant"}
    still = [k for k, v in libcosim.items() if np.ptp(v) == 0 and k.split(".")[0] not in constant
             and not any(f"{c.end_element}.{c.end_connector}" == k and c.start_element in constant
                         for c in system.connections)]
    assert not still, f"{path.name}: {still} never change in {T_END} s"


def test_master_reevaluates_feedthrough_where_libcosim_holds(case):
    """The unmodified master matches libcosim exactly when no connected output feeds through."""
    path, system, n, libcosim = case
    result = run_master(system, n)
    worst = max(compare(system, result, libcosim).values())
    if has_coupled_feedthrough(system):
        assert worst > DIFFERENT, (
            f"{path.name}: a connected feed-through output, yet the master matches libcosim "
            f"({worst:.3g}); has libcosim's scheme changed?")
    else:
        assert worst < RTOL, f"{path.name}: scaled difference {worst:.3g}"


def test_libcosim_holds_feedthrough_outputs():
    """``absorber.F(t_1)``: libcosim 0 (inputs held from ``t_0``, car at rest); master > 0.

    The master's value is ``F(x(t_1), v(t_1))``, re-read after setting the
    inputs of ``t_1``; libcosim's is what the absorber computed over the step.
    """
    path = SSP_DIR / "quarter_car_mmr.ssd"
    system = read_ssd(path)
    libcosim = run_libcosim(path, 2, [("absorber", "F"), ("vehicle", "x"), ("vehicle", "v")],
                            system.step_size)
    result = run_master(system, 2)
    assert libcosim["vehicle.x"][0] == 0.0 and libcosim["vehicle.v"][0] == 0.0
    assert libcosim["vehicle.x"][1] == pytest.approx(result["vehicle.x"][1], rel=1e-12)
    assert libcosim["vehicle.x"][1] > 0.0  # the road has moved the car
    assert libcosim["absorber.F"][1] == 0.0
    assert result["absorber.F"][1] > 0.0
