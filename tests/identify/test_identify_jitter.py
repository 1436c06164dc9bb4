"""Sample times with jitter (a logger that stamps each sample as it comes), force measured.

Found by driving the cores over jittered samples: clean rack-pinion data (thesis
Table 2.1, reflected mass about 250 kg; no hidden effect) sampled at 1 kHz with
+-30 % jitter in the time stamps was named ``compliance``, with a calibrated baseline
force NRMSE of 0.381 where the noise floor is 0.0056; the same motion sampled
uniformly gives ``none`` and 0.0096. The cause: a core then reported the inertia
force of a velocity jump for a hold as long as the *previous* step, and booked what a
hold of another length left undelivered (``physics/absorber.py`` now divides each jump
by the interval it spans, with nothing booked); over jittered samples every step
differs from the one before, so every sample's inertia force was off by the ratio of
two intervals (the rigid core's force
from the true motion, 500 Hz, +-30 % jitter: 45.6 % of its RMS off, 2.2 % with the
inertia reported for samples). Identify now drives the cores with ``sampled = 1``
(``AbsorberBase.sampled``): the jump over the interval before the sample, divided by
that interval (and the velocity ramping between samples).

The displacement's derivatives had a second, smaller fault on uneven samples: the
uniform grid they are computed on could overshoot the last sample, where the linear
interpolation then held the displacement constant and the end match took that for the
motion's end slope. The grid now runs from the first sample to the last.

Bound: ``none`` is named, and the jittered record's calibrated baseline comes within
1.4 times the uniform record's held-out force NRMSE (the same model fitted to the same
motion). Measured: 1.24 (rack-pinion, 0.0119 against 0.0096) and 1.15 (MMR, 0.0190
against 0.0166); 1.45 and 1.27 with the overshooting grid. The rack-pinion's excess
sits in the record's last ten samples (errors of 17-40 N there, about 2.3 N elsewhere):
the velocity derived from unevenly sampled displacement still bends away at the end
(0.9 mm/s over the last twelve samples, against a smooth 0.2 mm/s on uniform samples).
"""

import numpy as np
import pytest

import identify_cases as cases
import identify_truth as tr
from shockfmu.identify import identify
from shockfmu.identify.cli import main


def record(folder, variant, jitter, rate=1000.0):
    """Clean data of ``variant`` (force and voltage) at ``rate`` with time-stamp jitter."""
    rng = np.random.default_rng(11)
    mo, T = cases.motion(variant)
    dt = 1.0 / rate
    t = np.arange(0.0, T, dt)
    t = np.sort(t + rng.uniform(-jitter, jitter, len(t)) * dt)
    t[0] = 0.0
    truth = dict(cases.RP) if variant == "rack_pinion" else dict(cases.MMR)
    F, V = (tr.rack_pinion if variant == "rack_pinion" else tr.mmr)(t, mo, truth)
    meta = {k: truth[k] for k in ("R_internal", "R_external")}
    meta["variant"] = variant
    return tr.write_case(str(folder), f"{variant}_{jitter:g}", t, mo, F, V, seed=4, meta=meta)


@pytest.mark.parametrize("variant", ["rack_pinion", "mmr"])
def test_jittered_time_stamps_give_the_uniform_result(tmp_path, variant):
    uniform = identify([record(tmp_path, variant, 0.0)])
    jittered = identify([record(tmp_path, variant, 0.3)])
    assert not jittered.records[0].uniform
    e_u = uniform.calib["baseline"]["metrics"]["force_nrmse"]
    e_j = jittered.calib["baseline"]["metrics"]["force_nrmse"]
    assert jittered.verdict == "none", [(c.effect, round(c.score, 3)) for c in jittered.ranked]
    assert e_j <= 1.4 * e_u, (e_j, e_u)


def test_fmu_check_steps_at_the_jittered_time_stamps(tmp_path, capsys):
    # The FMU check steps the FMU at the record's own time stamps, with the .ssv's
    # sampled = 1, as identify drove the core: it reproduces identify's prediction over
    # jittered samples as over even ones (it refused uneven sampling before). Measured:
    # 0.0 of the force range from the prediction (bit for bit), force NRMSE 0.0085
    # against the data (0.0077 for the same motion sampled evenly); 0.02 bounds it at
    # about twice the held-out baseline's 0.0119.
    path = record(tmp_path, "rack_pinion", 0.3)
    assert main([path, "--out", str(tmp_path / "out"), "--check-fmu"]) == 0
    out = capsys.readouterr().out
    line = next(s for s in out.splitlines() if s.startswith("FMU check"))
    dev = float(line.split("against the data, ")[1].split(" of the force range")[0])
    nrmse = float(line.split("force NRMSE ")[1].split(" ")[0])
    assert dev < 1e-9, line
    assert nrmse < 0.02, line


def test_run_fmpy_refuses_bad_communication_points(monkeypatch):
    from shockfmu.errors import ParameterError
    from shockfmu.fmu import hosts
    from shockfmu.fmu.build import ensure_built

    fmu = ensure_built(["rack_pinion"])["rack_pinion"]
    with pytest.raises(ParameterError, match=r"times: must be finite and strictly increasing "
                                             r"\(t\[1\] = 0.002 s, t\[2\] = 0.002 s\)"):
        hosts.run_fmpy(fmu, {"v": [0.1, 0.1, 0.1]}, ["F"], times=[0.0, 0.002, 0.002, 0.003])
    with pytest.raises(ParameterError, match=r"4 communication points for 2 steps"):
        hosts.run_fmpy(fmu, {"v": [0.1, 0.1]}, ["F"], times=[0.0, 0.001, 0.002, 0.003])
    F = hosts.run_fmpy(fmu, {"v": [0.1, 0.1]}, ["F"], times=[0.0, 0.001, 0.0025])["F"]
    assert len(F) == 2 and all(np.isfinite(F))

    # An FMU that cannot vary its step (its model description read as saying so): uneven
    # points are refused, while time stamps that are even up to their rounding (0.1 * k)
    # are not.
    import fmpy

    read = fmpy.read_model_description

    def fixed_step(*args, **kwargs):
        md = read(*args, **kwargs)
        md.coSimulation.canHandleVariableCommunicationStepSize = False
        return md

    monkeypatch.setattr(fmpy, "read_model_description", fixed_step)
    with pytest.raises(ParameterError, match=r"canHandleVariableCommunicationStepSize is "
                                             r"false, but the communication points are uneven"):
        hosts.run_fmpy(fmu, {"v": [0.1, 0.1]}, ["F"], times=[0.0, 0.001, 0.0025])
    stamps = [0.1 * k for k in range(11)]
    assert len(set(np.diff(stamps))) > 1  # rounding: not all equal
    F = hosts.run_fmpy(fmu, {"v": [0.1] * 10}, ["F"], times=stamps)["F"]
    assert len(F) == 10 and all(np.isfinite(F))
