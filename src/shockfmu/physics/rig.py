"""Displacement-controlled bench rig (like the MTS 858 of the thesis) as a unit.

Outputs the imposed extension ``x`` and its rate ``v`` as functions of time:

* ``waveform = 0`` sine ``x = X sin(2 pi f t)``,
* ``waveform = 1`` linear chirp from ``frequency`` to ``f_end`` over ``duration``
  (phase ``2 pi (f0 t + (f1 - f0) t^2 / (2 T))``, held at ``f_end`` after ``T``),
* ``waveform = 2`` multi-sine: ``n_tones`` equal-amplitude tones between
  ``frequency`` and ``f_end`` (log-spaced) with Schroeder phases (low crest
  factor), scaled so the peak of the sum is at most ``amplitude``,
* ``waveform = 3`` replay of a CSV file (``profile_file``, columns ``time``
  and ``displacement``; the velocity is the slope of the linear interpolation).

Every output is a pure function of time, so the state is the time alone.
"""

import math

from shockfmu.errors import ParameterError
from shockfmu.tables import factor_to_si, header_name, read_rows, to_float
from shockfmu.physics.unit import PortedUnit, Var, check_parameters

WAVEFORMS = {0: "sine", 1: "chirp", 2: "multisine", 3: "csv"}


def read_profile_csv(path, column="displacement"):
    """Read ``time`` and ``column`` from a CSV file with a header row.

    The dialects of :mod:`shockfmu.tables` are read (``;`` or tab with a decimal
    comma, a byte-order mark, ``#`` comments, ``time [ms]``, ``displacement [mm]``).

    Parameters
    ----------
    path : str or path-like
        The CSV file.
    column : str
        Header of the displacement column.

    Returns
    -------
    ts, xs : list of float
        Strictly increasing times [s] and the column's values [m].

    Raises
    ------
    ParameterError
        Naming the file, the row and the column of the first bad cell.
    """
    where = f"profile_file = {path!r}"
    try:
        numbers, rows, delimiter = read_rows(path)
    except OSError as exc:
        raise ParameterError(f"{where}: cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{where}: not UTF-8 text") from None
    if not rows:
        raise ParameterError(f"{where}: empty file")
    header = [header_name(h) for h in rows[0]]
    names = [n for n, _ in header]
    cols = []
    for need, si in (("time", "s"), (column, "m")):
        if need not in names:
            raise ParameterError(f"{where}: missing column {need!r} "
                                 f"(columns: {rows[0]})")
        j = names.index(need)
        try:
            cols.append((j, factor_to_si(header[j][1], si)))
        except ValueError as exc:
            raise ParameterError(f"{where}: column {need!r}: {exc}") from None
    (it, kt), (ix, kx) = cols
    comma = delimiter != ","
    ts, xs = [], []
    for row_no, row in zip(numbers[1:], rows[1:]):
        try:
            t = to_float(row[it], comma) * kt
            x = to_float(row[ix], comma) * kx
        except (ValueError, IndexError):
            raise ParameterError(f"{where}, row {row_no}: non-numeric or "
                                 f"missing value in {row!r}") from None
        if not (math.isfinite(t) and math.isfinite(x)):
            raise ParameterError(f"{where}, row {row_no}: NaN or infinite")
        if ts and t <= ts[-1]:
            raise ParameterError(f"{where}, row {row_no}: time {t!r} does "
                                 f"not increase (previous {ts[-1]!r})")
        ts.append(t)
        xs.append(x)
    if len(ts) < 2:
        raise ParameterError(f"{where}: needs at least two rows")
    return ts, xs


class BenchRig(PortedUnit):
    """Unit: imposed displacement of a bench test (see module docstring)."""

    NAME = "bench_rig"
    DESCRIPTION = "Displacement-controlled bench rig: sine, chirp, multi-sine or CSV replay"
    PARAMETERS = (
        Var("waveform", "1", "0 sine, 1 chirp, 2 multi-sine, 3 CSV replay", 0.0, min=0.0,
            max=3.0),
        Var("frequency", "Hz", "Sine frequency; start frequency of chirp and multi-sine", 0.25,
            min=0.0, strict_min=True),
        Var("f_end", "Hz", "End frequency of chirp and multi-sine", 5.0, min=0.0,
            strict_min=True),
        Var("duration", "s", "Sweep time of the chirp", 10.0, min=0.0, strict_min=True),
        Var("n_tones", "1", "Number of tones of the multi-sine", 8.0, min=1.0, max=200.0),
        Var("amplitude", "m", "Displacement amplitude (peak)", 0.05, min=0.0),
        Var("offset", "m", "Static offset of the displacement", 0.0),
    )
    STRING_PARAMETERS = (("profile_file", "CSV file with columns time, displacement (waveform 3)"),)
    INPUTS = ()
    OUTPUTS = (
        Var("x", "m", "Imposed extension of the absorber"),
        Var("v", "m/s", "Imposed rate of extension"),
    )

    def __init__(self, profile_file="", **params):
        self.p = check_parameters(self.PARAMETERS, params)
        p = self.p
        kind = int(round(p["waveform"]))
        if kind != p["waveform"] or kind not in WAVEFORMS:
            raise ParameterError(f"waveform = {p['waveform']!r}: must be 0, 1, 2 or 3")
        self.kind = kind
        self.profile = None
        if kind == 3:
            if not profile_file:
                raise ParameterError("profile_file = '': waveform 3 (CSV replay) needs a file")
            self.profile = read_profile_csv(profile_file)
        if kind == 2:
            n = int(round(p["n_tones"]))
            f0, f1 = p["frequency"], p["f_end"]
            self.tones = [f0 * (f1 / f0) ** (k / max(n - 1, 1)) for k in range(n)]
            self.phases = [-math.pi * k * (k + 1) / n for k in range(n)]
            # Peak of the unit-amplitude sum over one period of the slowest tone.
            T = 1.0 / min(self.tones)
            peak = max(abs(sum(math.sin(2 * math.pi * f * (T * j / 4000.0) + ph)
                               for f, ph in zip(self.tones, self.phases))) for j in range(4000))
            self.scale = p["amplitude"] / peak if peak > 0 else 0.0
        self.inputs = []
        self.outputs = [0.0, 0.0]
        self.reset()

    def reset(self):
        """Back to t = 0."""
        self.t = 0.0
        self.evaluate()

    def motion(self, t):
        """``(x, v)`` at time ``t``.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        tuple of float
            Displacement [m] and velocity [m/s] of the actuator.
        """
        p = self.p
        X = p["amplitude"]
        if self.kind == 0:
            w = 2.0 * math.pi * p["frequency"]
            return p["offset"] + X * math.sin(w * t), X * w * math.cos(w * t)
        if self.kind == 1:
            f0, f1, T = p["frequency"], p["f_end"], p["duration"]
            if t <= T:
                ph = 2.0 * math.pi * (f0 * t + 0.5 * (f1 - f0) * t * t / T)
                f = f0 + (f1 - f0) * t / T
            else:
                ph = 2.0 * math.pi * (f0 * T + 0.5 * (f1 - f0) * T + f1 * (t - T))
                f = f1
            return p["offset"] + X * math.sin(ph), X * 2.0 * math.pi * f * math.cos(ph)
        if self.kind == 2:
            x = v = 0.0
            for f, ph in zip(self.tones, self.phases):
                w = 2.0 * math.pi * f
                x += math.sin(w * t + ph)
                v += w * math.cos(w * t + ph)
            return p["offset"] + self.scale * x, self.scale * v
        ts, xs = self.profile
        if t <= ts[0]:
            return p["offset"] + xs[0], 0.0
        if t >= ts[-1]:
            return p["offset"] + xs[-1], 0.0
        lo, hi = 0, len(ts) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if ts[mid] <= t:
                lo = mid
            else:
                hi = mid
        slope = (xs[hi] - xs[lo]) / (ts[hi] - ts[lo])
        return p["offset"] + xs[lo] + slope * (t - ts[lo]), slope

    def evaluate(self):
        """Outputs at the current time."""
        o = self.outputs
        o[_X], o[_V] = self.motion(self.t)

    def check_inputs(self, t):
        """No inputs: always admissible.

        Parameters
        ----------
        t : float
            Time of the check [s] (unused).
        """
        return None

    def step(self, t, h):
        """Advance to ``t + h``.

        Parameters
        ----------
        t : float
            Start of the step [s].
        h : float
            Step [s].
        """
        self.t = t + h
        self.evaluate()
        return None

    def get_state(self):
        """The time is the whole state.

        Returns
        -------
        dict
            ``{"t": time [s]}``.
        """
        return {"t": self.t}

    def set_state(self, state):
        """Restore the time.

        Parameters
        ----------
        state : dict
            A value of :meth:`get_state`.
        """
        self.t = state["t"]
        self.evaluate()


_X, _V = int(BenchRig.OUT.x), int(BenchRig.OUT.v)
