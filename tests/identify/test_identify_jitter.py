"""Sample times with jitter (a logger that stamps each sample as it comes), force measured.

Found by driving the cores over jittered samples: clean rack-pinion data (thesis
Table 2.1, reflected mass about 250 kg; no hidden effect) sampled at 1 kHz with
+-30 % jitter in the time stamps was named ``compliance``, with a calibrated baseline
force NRMSE of 0.381 where the noise floor is 0.0056; the same motion sampled
uniformly gives ``none`` and 0.0096. The cause: a core reports the inertia force of
a velocity jump for a hold as long as the *previous* step, and books what a hold of
another length leaves undelivered (``physics/absorber.py``), as a co-simulation host
needs; over jittered samples every step differs from the one before, so every
sample's inertia force was off by the ratio of two intervals (the rigid core's force
from the true motion, 500 Hz, +-30 % jitter: 45.6 % of its RMS off, 2.2 % with the
inertia reported for samples). Identify now drives the cores with ``sampled = 1``
(``AbsorberBase.sampled``): the jump over the interval before the sample, divided by
that interval, no catch-up (and the velocity ramping between samples).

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


def test_fmu_check_refuses_jittered_data_with_a_message(tmp_path, capsys):
    # The FMU check drives the FMU as a host does (fixed steps, the host's inertia report),
    # which uneven samples are not: a clear refusal, after the identification is written.
    path = record(tmp_path, "rack_pinion", 0.3)
    assert main([path, "--out", str(tmp_path / "out"), "--check-fmu"]) == 2
    err = capsys.readouterr().err
    assert "rack_pinion_0.3.csv: uneven sampling" in err, err
    assert (tmp_path / "out" / "rack_pinion.ssv").is_file()
