"""Sensor noise of a measured channel, estimated from the data alone.

A rig's motion and the absorber's response are smooth on the scale of a few
samples, white sensor noise is not. The fourth difference
``d_k = y_{k-2} - 4 y_{k-1} + 6 y_k - 4 y_{k+1} + y_{k+2}`` removes a
polynomial of degree 3 exactly and multiplies white noise of standard
deviation ``sigma`` by ``sqrt(1 + 16 + 36 + 16 + 1) = sqrt(70)``. A robust
scale of ``d`` (the median absolute deviation, ``1.4826 MAD`` for Gaussian
noise) ignores the few samples where the signal itself is not smooth
(impacts, clutch engagement), so ``sigma = 1.4826 MAD(d) / sqrt(70)``.

The *noise floor* of a channel is the NRMSE a perfect model would leave:
``sigma / RMS(y)``.
"""

import math

import numpy as np

#: sum of squared coefficients of the fourth difference (1, -4, 6, -4, 1)
C4 = 70.0


def noise_std(y):
    """Standard deviation of white noise on ``y`` (robust fourth-difference estimate).

    Parameters
    ----------
    y : array_like
        Samples of one channel [its unit].

    Returns
    -------
    float
        Noise standard deviation [the unit of ``y``].

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(0.0, 10.0, 1e-3)
    >>> y = np.sin(2 * np.pi * t) + rng.normal(0.0, 0.01, len(t))
    >>> round(float(noise_std(y)), 3)
    0.01
    """
    y = np.asarray(y, float)
    if len(y) < 8:
        return 0.0
    d = y[:-4] - 4.0 * y[1:-3] + 6.0 * y[2:-2] - 4.0 * y[3:-1] + y[4:]
    mad = float(np.median(np.abs(d - np.median(d))))
    return 1.4826 * mad / math.sqrt(C4)


def floors(records):
    """Noise of every channel and the NRMSE floors of force and voltage.

    Parameters
    ----------
    records : list of Record
        The data.

    Returns
    -------
    dict
        ``{"displacement_std": m, "force_std": N, "voltage_std": V,
        "force_nrmse_floor": x, "voltage_nrmse_floor": y}`` (``None`` for an
        absent channel), pooled over the records.
    """
    out = {}
    for key, unit in (("x", "displacement"), ("force", "force"), ("voltage", "voltage"),
                      ("current", "current")):
        ys = [getattr(r, key) for r in records]
        if any(y is None for y in ys):
            out[f"{unit}_std"] = None
            continue
        s2 = sum(noise_std(y) ** 2 * len(y) for y in ys) / sum(len(y) for y in ys)
        out[f"{unit}_std"] = math.sqrt(s2)
        if key in ("force", "voltage"):
            rms = math.sqrt(float(np.mean(np.concatenate(ys) ** 2)))
            out[f"{unit}_nrmse_floor"] = math.sqrt(s2) / rms if rms > 0 else None
    out.setdefault("force_nrmse_floor", None)
    out.setdefault("voltage_nrmse_floor", None)
    return out
