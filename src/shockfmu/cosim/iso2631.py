"""ISO 2631-1 frequency weighting Wk (vertical whole-body vibration, seated).

The weighting is defined by its transfer function (ISO 2631-1:1997, Annex A),
the product of four sections in ``s = j 2 pi f``:

band limiting, high-pass (``f1 = 0.4 Hz``, ``Q1 = 1/sqrt 2``)::

    Hh = s^2 / (s^2 + w1 s / Q1 + w1^2)

band limiting, low-pass (``f2 = 100 Hz``, ``Q2 = 1/sqrt 2``)::

    Hl = w2^2 / (s^2 + w2 s / Q2 + w2^2)

acceleration-velocity transition (``f3 = f4 = 12.5 Hz``, ``Q4 = 0.63``)::

    Ht = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)

upward step (``f5 = 2.37 Hz``, ``Q5 = 0.91``, ``f6 = 3.35 Hz``, ``Q6 = 0.91``)::

    Hs = (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)

The digital filter transforms each section with the bilinear transform
``s = 2 fs (z - 1) / (z + 1)`` (what ``scipy.signal.bilinear`` does; here in
closed form for second-order sections, so that no part of ``scipy.signal``
is imported), pre-warping its characteristic frequencies so that they are
kept exactly.  When the sampling rate is too low for the 100 Hz band limit
(``f2 > 0.45 fs``), that section is left out: the sampled signal has no
content there anyway.

:class:`WkFilter` runs the cascade on a signal that comes in chunks, keeping
its state between them, so that a long run is weighted while it is recorded.
It filters in blocks of ``L`` samples with the state-space form of the
cascade: within a block the output is the convolution with the first ``L``
samples of the impulse response plus the free response from the block's
initial state, both a matrix product; only the state is carried from block
to block in a Python loop.  The result is the recursion's (``sosfilt``'s)
to rounding.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["WK", "WkFilter", "wk_gain", "wk_sos", "wk_filter", "wk_rms"]

#: Parameters of Wk (ISO 2631-1:1997, Table A.2).
WK = {"f1": 0.4, "Q1": 1.0 / math.sqrt(2.0), "f2": 100.0, "Q2": 1.0 / math.sqrt(2.0),
      "f3": 12.5, "f4": 12.5, "Q4": 0.63, "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91}


def _sections(w):
    """The four analog sections as ``(b, a)`` in descending powers of ``s``."""
    p = WK
    w1, w2, w3, w4, w5, w6 = (w(p[k]) for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    hp = ([1.0, 0.0, 0.0], [1.0, w1 / p["Q1"], w1 * w1])
    lp = ([0.0, 0.0, w2 * w2], [1.0, w2 / p["Q2"], w2 * w2])
    # Ht = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2), multiplied through by w4^2
    tr = ([0.0, w4 * w4 / w3, w4 * w4], [1.0, w4 / p["Q4"], w4 * w4])
    st = ([1.0, w5 / p["Q5"], w5 * w5], [1.0, w6 / p["Q6"], w6 * w6])
    return hp, lp, tr, st


def wk_gain(f):
    """Magnitude of the analog Wk weighting at frequency ``f``.

    Parameters
    ----------
    f : float or array_like
        Frequency [Hz].

    Returns
    -------
    float or ndarray
        ``|Wk(j 2 pi f)|`` [-].

    Examples
    --------
    >>> round(float(wk_gain(1.0)), 3), round(float(wk_gain(8.0)), 3)
    (0.482, 1.036)
    """
    s = 2j * np.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for b, a in _sections(lambda x: 2.0 * math.pi * x):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return np.abs(h)


def _bilinear2(b, a, fs):
    """Bilinear transform of ``b(s) / a(s)`` (both of degree <= 2, descending powers).

    Multiplying ``b(2 fs (z-1)/(z+1))`` through by ``(z+1)^2`` gives the
    coefficients of ``z^2, z, 1``; the row is normalised by the ``z^2``
    coefficient of the denominator (``[b0, b1, b2, 1, a1, a2]`` in ``z^-1``).
    """
    k = 2.0 * fs

    def z_poly(c):
        c2, c1, c0 = c
        return (c2 * k * k + c1 * k + c0, 2.0 * (c0 - c2 * k * k), c2 * k * k - c1 * k + c0)

    bz, az = z_poly(b), z_poly(a)
    return np.array([*(x / az[0] for x in bz), *(x / az[0] for x in az)])


def wk_sos(fs):
    """Second-order sections of the digital Wk filter at sampling rate ``fs``.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz]; at least ``2 * 12.5 / 0.45`` (about 56 Hz).

    Returns
    -------
    ndarray, shape (n, 6)
        Rows ``[b0, b1, b2, 1, a1, a2]`` (the layout of ``scipy.signal.sosfilt``).

    Raises
    ------
    ValueError
        If ``fs`` is too low to keep the weighting's transition frequencies.
    """
    if not fs > 2.0 * WK["f3"] / 0.45:
        raise ValueError(f"fs = {fs:g} Hz: the Wk filter needs fs > {2 * WK['f3'] / 0.45:.3g} Hz")

    def warped(f):
        # Bilinear pre-warping: the digital filter matches the analog one at f.
        return 2.0 * fs * math.tan(math.pi * f / fs)

    rows = []
    for k, (b, a) in enumerate(_sections(warped)):
        if k == 1 and WK["f2"] > 0.45 * fs:
            continue  # the 100 Hz band limit is above what the samples can hold
        rows.append(_bilinear2(b, a, fs))
    return np.array(rows)


def _state_space(sos):
    """``(A, B, C, D)`` of the cascade of ``sos`` (transposed direct form II sections)."""
    n = 2 * len(sos)
    A = np.zeros((n, n))
    B = np.zeros(n)
    C = np.zeros(n)
    D = 1.0
    # Section i: y = b0 u + z1; z1' = b1 u - a1 y + z2; z2' = b2 u - a2 y, with u the
    # output of section i-1: u = C_prev x + D_prev u_0, accumulated in (C, D).
    for i, (b0, b1, b2, _a0, a1, a2) in enumerate(sos):
        j = 2 * i
        g1, g2 = b1 - a1 * b0, b2 - a2 * b0  # the section's input gain to z1, z2
        A[j, :j] = g1 * C[:j]
        A[j + 1, :j] = g2 * C[:j]
        A[j, j], A[j, j + 1], A[j + 1, j] = -a1, 1.0, -a2
        B[j], B[j + 1] = g1 * D, g2 * D
        C = b0 * C
        C[j] = 1.0
        D = b0 * D
    return A, B, C, D


class WkFilter:
    """The digital Wk weighting as a filter with state, for a signal in chunks.

    Parameters
    ----------
    fs : float
        Sampling rate [Hz] (see :func:`wk_sos`).
    block : int
        Samples per block of the block filter (see the module docstring).

    Examples
    --------
    Filtering a signal in two pieces gives the same as in one, to rounding:

    >>> import numpy as np
    >>> a = np.sin(np.linspace(0.0, 60.0, 3000))
    >>> f = WkFilter(500.0)
    >>> y = np.concatenate([f(a[:1234]), f(a[1234:])])
    >>> bool(np.allclose(y, WkFilter(500.0)(a), rtol=0, atol=1e-11))
    True
    """

    def __init__(self, fs, block=256):
        self.fs = float(fs)
        self.sos = wk_sos(self.fs)
        A, B, C, D = _state_space(self.sos)
        L = int(block)
        n = len(B)
        # powers[i] = A^i, i = 0 .. L
        powers = np.empty((L + 1, n, n))
        powers[0] = np.eye(n)
        for i in range(L):
            powers[i + 1] = A @ powers[i]
        obs = np.einsum("j,ijk->ik", C, powers[:L])  # C A^i, shape (L, n)
        ctrl = powers[:L] @ B  # A^i B, shape (L, n)
        h = np.concatenate([[D], obs[:-1] @ B])  # impulse response h[0..L-1]
        idx = np.arange(L)
        lag = idx[:, None] - idx[None, :]
        toe = np.where(lag >= 0, h[np.clip(lag, 0, None)], 0.0)  # toe[i, j] = h[i - j]
        self._L = L
        self._A, self._B, self._C, self._D = A, B, C, D
        self._AL = powers[L]
        self._obs_T = obs.T.copy()  # (n, L)
        self._toe_T = toe.T.copy()  # (L, L): U @ toe_T gives the zero-state outputs
        self._gain_T = ctrl[::-1].copy()  # (L, n): U @ gain_T = sum_j A^(L-1-j) B u_j
        self.state = np.zeros(n)

    def __call__(self, u):
        """Filter the next chunk ``u`` (1-D); returns the weighted chunk."""
        u = np.asarray(u, dtype=float)
        L = self._L
        nb = len(u) // L
        out = np.empty(len(u))
        x = self.state
        if nb:
            # einsum, not @: a multi-threaded BLAS on a busy or single core (taskset) makes
            # a (nb, 256) x (256, 256) product 100 times slower than this loop.
            U = u[: nb * L].reshape(nb, L)
            drive = np.einsum("bj,jk->bk", U, self._gain_T)  # state increment of each block
            starts = np.empty((nb, len(x)))
            AL = self._AL
            for k in range(nb):
                starts[k] = x
                x = AL @ x + drive[k]
            out[: nb * L] = (np.einsum("bj,jk->bk", U, self._toe_T)
                             + np.einsum("bn,nk->bk", starts, self._obs_T)).ravel()
        A, B, C, D = self._A, self._B, self._C, self._D
        for i in range(nb * L, len(u)):  # the tail shorter than a block, sample by sample
            out[i] = C @ x + D * u[i]
            x = A @ x + B * u[i]
        self.state = x
        return out


def wk_filter(a, fs):
    """Weight an acceleration signal with Wk.

    Parameters
    ----------
    a : array_like
        Acceleration [m/s^2], uniformly sampled.
    fs : float
        Sampling rate [Hz].

    Returns
    -------
    ndarray
        The weighted acceleration [m/s^2].
    """
    return WkFilter(fs)(a)


def wk_rms(a, fs, settle=0.0):
    """Wk-weighted RMS acceleration (ISO 2631-1 basic evaluation).

    Parameters
    ----------
    a : array_like
        Acceleration [m/s^2], uniformly sampled.
    fs : float
        Sampling rate [Hz].
    settle : float
        Time [s] at the start left out of the RMS (filter transient).

    Returns
    -------
    float
        ``a_w`` [m/s^2].
    """
    aw = wk_filter(a, fs)
    n0 = min(int(round(settle * fs)), max(len(aw) - 1, 0))
    aw = aw[n0:]
    return float(np.sqrt(np.mean(aw * aw))) if len(aw) else float("nan")
