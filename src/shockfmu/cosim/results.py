"""Results of a co-simulation run: CSV with units, summary, plots, progress bar.

Summary metrics
---------------
* average and peak harvested power per absorber and in total: the average
  is ``(E_harvested(T) - E_harvested(0)) / T`` when the absorber has that
  output (else the time average of ``P_load``), the peak is ``max P_load``;
* RMS absorber velocity ``v`` and RMS / peak suspension travel ``x`` (the
  absorber's inputs, i.e. the connected vehicle outputs after the
  connection's ``factor``/``offset``);
* ISO 2631-1 Wk-weighted RMS body acceleration (:mod:`shockfmu.cosim.iso2631`)
  of the vehicle's ``a_s`` (or ``a_heave``);
* RMS dynamic tire load (every output named ``F_tire_dyn*``) over the
  static load of that tire. The master knows no vehicle, so the static load
  comes from the caller: a number, a dict (component -> N), or a rule
  ``static_load(component, variable, parameters) -> N or None`` such as
  :func:`shockfmu.scenarios.vehicles.static_tire_load`, which knows the
  vehicles of the shipped systems. Without one the ratio reads "n/a".

The figures are computed on a uniform grid ``t_0 + k h``: the run's own
communication points for a fixed step ``h`` (a shorter last step is left
out of them), else linear interpolation at ``h = min(step, 2 ms)`` with the
run's initial step.

Streaming
---------
A :class:`Recorder` receives the communication points of a run in chunks
while it goes on.  It can keep them (what :meth:`Master.run
<shockfmu.cosim.master.Master.run>` does by default), write them to a CSV
file (a temporary file in the target folder, renamed when the run is done,
so that a reader never sees half a file), update the summary figures
(:class:`SummaryAccumulator`: sums, extremes, the Wk filter's state) and a
min/max envelope for the plots (:class:`Envelope`).  Without keeping, memory
is bounded by the chunk size, not by the length of the run.
"""

from __future__ import annotations

import math
import os
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shockfmu.errors import ParameterError
from shockfmu.outputs import replaced_atomically, temp_path
from shockfmu.cosim.iso2631 import WK, WkFilter

__all__ = ["BOND_MISMATCH_LIMIT", "CsvWriter", "Envelope", "ProgressBar", "Recorder", "Result",
           "Summary", "SummaryAccumulator", "bond_warnings", "plot_result", "summarize",
           "write_csv"]

#: Sampling rate below which the Wk weighting is not applied [Hz] (see iso2631.wk_sos).
_WK_MIN_FS = 2.0 * WK["f3"] / 0.45

#: Names of body-acceleration outputs, most specific first.
BODY_ACCELERATIONS = ("a_s", "a_heave", "a_body", "a_z")


@dataclass
class Result:
    """What :meth:`shockfmu.cosim.Master.run` returns.

    Attributes
    ----------
    system : str
        System name.
    time : ndarray
        Communication points [s]; for ``"adaptive"`` the accepted ones (with
        step doubling also the midpoint of each accepted step).
    values : dict
        ``"component.variable"`` -> ndarray, one value per time: every Real
        output, and every connected input (``factor * start + offset``).
    units : dict
        ``"component.variable"`` -> unit symbol or ``None``.
    accepted_steps, rejected_steps : int
        Macro steps taken and steps rolled back.
    step_sizes : ndarray
        Differences of ``time`` [s].
    ledger : shockfmu.cosim.ledger.LedgerReport or None
        Energy ledger of the absorbers (``None`` without power bonds).
    order : list of str
        Gauss-Seidel order of the components.
    loops : list of str
        Algebraic loops found (descriptions).
    loop_stats : dict
        Loop solves, fixed-point and Newton iterations, FMU evaluations.
    wall_time : float
        Seconds spent in the run (setup to last step).
    messages : dict
        Component -> log messages the FMUs sent (warnings and worse).
    parameters : dict
        Component -> {name: value}: start values of the parameters as given
        to the FMUs (the modelDescription's, overridden by the system's).
    partial : str or None
        Why the run ended before its stop time (``"interrupted at t = ..."``),
        ``None`` for a complete run.
    recording : Recorder or None
        What received the communication points; when it did not keep them,
        ``time`` and ``values`` are empty and the summary and plots come
        from what it computed while the run went on.
    """

    system: str
    time: np.ndarray
    values: dict
    units: dict
    algorithm: str
    step: float
    extrapolation: int
    tol: float
    accepted_steps: int
    rejected_steps: int
    step_sizes: np.ndarray
    ledger: object = None
    order: list = field(default_factory=list)
    loops: list = field(default_factory=list)
    loop_stats: dict = field(default_factory=dict)
    wall_time: float = 0.0
    messages: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    partial: str | None = None
    recording: object = None

    def __getitem__(self, name):
        return self.values[name]

    def __contains__(self, name):
        return name in self.values

    @property
    def names(self):
        """Signal names in column order."""
        return list(self.values)

    def to_csv(self, path, every=1):
        """Write the signals as CSV with units in the header; see :func:`write_csv`.

        Parameters
        ----------
        path : path-like
            File to write (parent directories are created).
        every : int
            Write every ``every``-th communication point (1: all); the last one
            is always written.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        return write_csv(self, path, every)

    def summary(self, settle=None, static_load=None):
        """The :class:`Summary` of the run; see :func:`summarize`.

        For a run whose recorder did not keep the signals, the summary is the
        one the recorder computed while the run went on (``settle`` must then
        be the recorder's or ``None``).

        Parameters
        ----------
        settle : float, optional
            Time at the start left out of the RMS figures [s]; default 0, or
            the recorder's for a run whose signals were not kept.
        static_load : float, dict or callable, optional
            Static load of the tires [N]: one value, a dict component -> load,
            or a rule ``static_load(component, variable, parameters)``; see
            :func:`summarize`.

        Returns
        -------
        Summary
            The key figures of the run.
        """
        return summarize(self, settle=settle, static_load=static_load)


def _unit_label(unit):
    return unit if unit else "-"


@dataclass
class Summary:
    """Key figures of a run (SI units).

    Attributes
    ----------
    duration : float
        Simulated time [s].
    absorbers : dict
        Absorber -> {"P_avg" [W], "P_peak" [W], "v_rms" [m/s], "x_rms" [m],
        "x_peak" [m]}.
    P_avg_total, P_peak_total : float
        Sum over the absorbers of the average power; peak of the summed power [W].
    a_w : dict
        Signal -> Wk-weighted RMS acceleration [m/s^2].
    tire_load : dict
        Signal -> RMS dynamic tire load / static load [-] (``None`` when the
        static load is unknown) .
    steps : str
        Accepted and rejected steps, and the algorithm.
    ledger : LedgerReport or None
    system : str
        Name of the system.
    wall_time : float or None
        Wall time of the run [s] (loading the FMUs included).
    partial : str or None
        Why the run ended early (its figures cover only what was done).
    """

    duration: float
    absorbers: dict
    P_avg_total: float
    P_peak_total: float
    a_w: dict
    tire_load: dict
    steps: str
    ledger: object = None
    system: str = ""
    wall_time: float | None = None
    partial: str | None = None

    def as_dict(self):
        """Plain data.

        Returns
        -------
        dict
            ``duration`` [s], ``absorbers`` (absorber -> ``P_avg``, ``P_peak``
            [W], ``v_rms`` [m/s], ``x_rms``, ``x_peak`` [m]), ``P_avg_total``,
            ``P_peak_total`` [W], ``a_w`` [m/s^2], ``tire_load`` [-], ``steps``
            and ``partial`` (text); the ledger, system and wall time are left out.
        """
        return {"duration": self.duration, "absorbers": self.absorbers,
                "P_avg_total": self.P_avg_total, "P_peak_total": self.P_peak_total,
                "a_w": self.a_w, "tire_load": self.tire_load, "steps": self.steps,
                "partial": self.partial}

    def format(self):
        """A readable text block.

        Returns
        -------
        str
            One line per figure, travel in mm and the other figures in the SI
            units of :class:`Summary`, then the energy ledger if there is one.
        """
        lines = [f"co-simulation summary ({self.duration:g} s; {self.steps})"]
        if self.partial:
            lines.append(f"  PARTIAL RESULTS: {self.partial}")
        if self.system:
            speed = ""
            if self.wall_time:
                speed = (f" (run in {self.wall_time:.3g} s, "
                         f"{self.duration / self.wall_time:.3g} x real time)")
            lines.append(f"  system: {self.system}{speed}")
        for name, m in self.absorbers.items():
            lines.append(
                f"  {name}: P_avg = {m['P_avg']:.4g} W, P_peak = {m['P_peak']:.4g} W, "
                f"v_rms = {m['v_rms']:.4g} m/s, travel rms = {1e3 * m['x_rms']:.4g} mm, "
                f"peak = {1e3 * m['x_peak']:.4g} mm")
        if self.absorbers:
            lines.append(f"  total harvested: P_avg = {self.P_avg_total:.4g} W, "
                         f"P_peak = {self.P_peak_total:.4g} W")
        for name, aw in self.a_w.items():
            lines.append(f"  ISO 2631-1 Wk-weighted RMS acceleration {name}: {aw:.4g} m/s^2")
        for name, r in self.tire_load.items():
            text = "n/a (static load unknown)" if r is None else f"{r:.4g}"
            lines.append(f"  RMS dynamic tire load / static load {name}: {text}")
        if self.ledger is not None:
            lines.append(self.ledger.format())
            lines += bond_warnings(self.ledger)
        return "\n".join(lines)


BOND_MISMATCH_LIMIT = 1e-3
"""Largest ``|E_vehicle - E_mech| / |E_mech|`` of a power bond without a warning [-].

``E_mech`` is the work the absorber booked for the velocity it held, ``E_vehicle``
the work the vehicle gave up for the force it held (:mod:`shockfmu.cosim.ledger`);
their difference is energy the coupling made or destroyed.  Measured over 1 s
(``benchmarks/bench_adaptive_accuracy.py`` systems): fixed steps of 25 us and
0.1 ms stay at or below 1.7e-4 (the semi-active quarter car 6.8e-4, the same at
both steps); the adaptive ball-screw run at tol 1e-3 that is 54 % off in travel
has 1.6e-3, the fixed 1 ms ball-screw run (6 % off) 5.6e-3."""


def bond_warnings(ledger, limit=BOND_MISMATCH_LIMIT):
    """``warning:`` lines for power bonds whose two sides disagree by more than ``limit``.

    Parameters
    ----------
    ledger : shockfmu.cosim.ledger.LedgerReport
        The run's energy ledger.
    limit : float
        Largest ``|E_vehicle - E_mech|`` as a fraction of ``|E_mech|`` [-].

    Returns
    -------
    list of str
        One line per bond beyond the limit (none for a consistent run).

    Examples
    --------
    >>> from shockfmu.cosim.ledger import BondEnergy, LedgerReport
    >>> e = BondEnergy("damper", "car", E_mech=61.7, E_coupling=62.4, E_vehicle=61.8,
    ...                E_harvested=27.6, E_loss=34.1, E_stored=0.0,
    ...                interface_residual=0.6, interface_residual_abs=2.7)
    >>> print(bond_warnings(LedgerReport([e]))[0][:62])
    warning: absorber 'damper': the vehicle side of its bond (61.8
    """
    lines = []
    for e in ledger.entries:
        if e.E_mech is None or e.E_vehicle is None:
            continue
        diff = e.E_vehicle - e.E_mech
        ref = max(abs(e.E_mech), abs(e.E_vehicle))
        if abs(diff) > limit * ref and abs(diff) > 1e-9:
            lines.append(
                f"warning: absorber '{e.absorber}': the vehicle side of its bond "
                f"({e.E_vehicle:.4g} J) and the absorber's E_mech ({e.E_mech:.4g} J) differ by "
                f"{diff:+.3g} J ({100.0 * abs(diff) / ref:.2g} % > {100.0 * limit:g} %): "
                f"the coupling {'destroyed' if diff > 0 else 'made'} that energy, and the "
                "results may be far off; use a smaller step (or tolerance)")
    return lines


def _csv_header(names, units):
    return ",".join(["time [s]"] + [f"{n} [{_unit_label(units.get(n))}]" for n in names])


class CsvWriter:
    """Rows of a run to a CSV file, chunk by chunk, thinned to every ``every``-th.

    The rows go to a temporary file in the target folder, which :meth:`close`
    renames to ``path``: a reader sees the previous file or the complete new
    one, never a mixture.  The last row written is always the last one
    received, whatever ``every`` is.

    Parameters
    ----------
    path : path-like
        Final file (its folder is created).
    names : list of str
        Column names after ``time``.
    units : dict
        Name -> unit symbol.
    every : int
        Keep row ``0, every, 2 every, ...`` and the last one (``every >= 1``).
    """

    _FMT = "%.10g"

    def __init__(self, path, names, units, every=1):
        every = _positive_int(every, "every")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.every = every
        self._tmp = temp_path(self.path)
        self._file = open(self._tmp, "w", encoding="utf-8", newline="\n")  # noqa: SIM115
        self._file.write(_csv_header(names, units) + "\n")
        self._row = ",".join([self._FMT] * (len(names) + 1)) + "\n"
        self._count = 0  # rows received
        self._pending = None  # the last row received, if it was thinned out

    def write(self, times, rows):
        """Append the rows ``rows`` (shape ``(n, len(names))``) at ``times``.

        Only the rows whose running index (over all chunks) is a multiple of
        ``every`` are written now; the last one received is held back until
        :meth:`close` if it was thinned out.

        Parameters
        ----------
        times : ndarray, shape (n,)
            Communication points [s].
        rows : ndarray, shape (n, len(names))
            Values at ``times``, column ``j`` in the unit of ``names[j]``
            [unit of the column, as in ``units``].
        """
        n = len(times)
        if not n:
            return
        i0 = (-self._count) % self.every
        block = np.column_stack([times[i0::self.every], rows[i0::self.every]])
        if len(block):
            self._file.write((self._row * len(block)) % tuple(block.ravel()))
        last_kept = (self._count + n - 1) % self.every == 0
        self._pending = None if last_kept else np.concatenate([[times[-1]], rows[-1]])
        self._count += n

    def close(self):
        """Write the last row if it was thinned out, then rename the file into place.

        Calling it again does nothing more.

        Returns
        -------
        pathlib.Path
            The final file, ``path``.
        """
        if self._file is None:
            return self.path
        if self._pending is not None:
            self._file.write(self._row % tuple(self._pending))
        self._file.close()
        self._file = None
        os.replace(self._tmp, self.path)
        return self.path

    def discard(self):
        """Drop the temporary file (the previous ``path``, if any, stays)."""
        if self._file is not None:
            self._file.close()
            self._file = None
        self._tmp.unlink(missing_ok=True)


def _positive_int(value, what):
    try:
        ok = int(value) == value and int(value) >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ParameterError(f"{what} = {value!r}: must be an integer >= 1")
    return int(value)


def write_csv(result, path, every=1):
    """Write a :class:`Result` as CSV: ``time [s],<component>.<var> [unit],...``.

    Parameters
    ----------
    result : Result
        The run; its recorder must have kept the signals.
    path : path-like
        File to write (parent directories are created); written to a
        temporary file in the same folder and renamed.
    every : int
        Write every ``every``-th communication point (1: all); the last one
        is always written.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ParameterError
        For a run whose recorder did not keep the signals (its CSV was
        written while it ran, see :class:`Recorder`).
    """
    if not result.values and result.recording is not None and not result.recording.keep:
        raise ParameterError("this run's signals were not kept; its recorder wrote them "
                             f"while it ran ({result.recording.csv_path or 'no CSV file'})")
    names = result.names
    w = CsvWriter(path, names, result.units, every)
    try:
        rows = np.column_stack([result.values[n] for n in names]) if names else \
            np.zeros((len(result.time), 0))
        w.write(np.asarray(result.time, dtype=float), rows)
    except BaseException:
        w.discard()
        raise
    return w.close()


def _uniform_step(algorithm, step):
    """Step of the uniform grid the summary figures are computed on [s]."""
    return float(step) if algorithm != "adaptive" else min(float(step), 2e-3)


class SummaryAccumulator:
    """The :class:`Summary` figures, updated chunk by chunk.

    The chunks are brought to the uniform grid ``t_0 + k h`` first (a point
    of the run within ``1e-6 h`` of a grid point is taken as it is, others
    are linearly interpolated), then every figure is a running sum or
    extreme, and the Wk weighting a filter that keeps its state from chunk
    to chunk. Feeding a run in one chunk or in many gives the same figures
    to rounding.

    Parameters
    ----------
    names : list of str
        ``"component.variable"`` of the columns.
    t0 : float
        Start time [s].
    h : float
        Step of the uniform grid [s].
    settle : float
        Seconds at the start left out of the RMS figures.
    """

    def __init__(self, names, t0, h, settle=0.0):
        settle = float(settle)
        if not (math.isfinite(settle) and settle >= 0.0):
            raise ParameterError(f"settle = {settle!r} s: must be a finite number >= 0")
        self.names = list(names)
        self.t0, self.h, self.settle = float(t0), float(h), settle
        self.fs = 1.0 / self.h
        col = {n: j for j, n in enumerate(self.names)}
        comps = {}
        for name in self.names:
            comp, _, var = name.partition(".")
            comps.setdefault(comp, set()).add(var)
        self._comps = comps
        self.absorbers = {}  # comp -> column indices
        for comp, vars_ in comps.items():
            if "P_load" in vars_ and "F" in vars_:
                self.absorbers[comp] = {k: col.get(f"{comp}.{k}")
                                        for k in ("P_load", "E_harvested", "v", "x")}
        self.body = {}  # name -> column of the body acceleration
        self.tires = {}  # name -> column of a dynamic tire load
        for comp, vars_ in comps.items():
            if comp in self.absorbers:
                continue
            for var in BODY_ACCELERATIONS:
                if var in vars_:
                    self.body[f"{comp}.{var}"] = col[f"{comp}.{var}"]
                    break
            for var in sorted(vars_):
                if var.startswith("F_tire_dyn"):
                    self.tires[f"{comp}.{var}"] = col[f"{comp}.{var}"]
        use_wk = math.isfinite(self.fs) and self.fs > _WK_MIN_FS
        self._wk = {n: WkFilter(self.fs) for n in self.body} if use_wk else {}
        rms_cols = [c for m in self.absorbers.values() for c in (m["v"], m["x"]) if c is not None]
        self._rms_cols = sorted(set(rms_cols) | set(self.tires.values()))
        self._sumsq = np.zeros(len(self._rms_cols))
        self._n_settled = 0
        self._wk_sumsq = dict.fromkeys(self._wk, 0.0)
        p_cols = [m["P_load"] for m in self.absorbers.values()]
        self._p_cols = p_cols
        self._p_max = np.full(len(p_cols), -np.inf)
        self._p_int = np.zeros(len(p_cols))
        self._psum_max = -np.inf
        x_cols = [m["x"] for m in self.absorbers.values() if m["x"] is not None]
        self._x_cols = x_cols
        self._x_max = np.zeros(len(x_cols))
        self._k = 0  # next grid index
        self._prev = None  # last point received (t, row)
        self._prev_u = None  # last grid point (t, P_load values)
        self.n = 0  # grid points so far
        self.first = self.last = None  # (t, row) of the first and last grid point

    # -- the uniform grid
    def _grid(self, times, rows):
        h, t0 = self.h, self.t0
        tol = 1e-6 * h
        if self._prev is not None:
            times = np.concatenate([[self._prev[0]], times])
            rows = np.vstack([self._prev[1], rows])
        self._prev = (times[-1], rows[-1].copy())
        k_hi = int(math.floor((times[-1] - t0) / h + 1e-6))
        if k_hi < self._k:
            return times[:0], rows[:0]
        g = t0 + h * np.arange(self._k, k_hi + 1)
        self._k = k_hi + 1
        idx = np.minimum(np.searchsorted(times, g - tol), len(times) - 1)
        exact = np.abs(times[idx] - g) <= tol
        if exact.all():
            return times[idx], rows[idx]
        lo = np.maximum(idx - 1, 0)
        dt = times[idx] - times[lo]
        w = np.where(exact | (dt <= 0), 0.0, (g - times[lo]) / np.where(dt > 0, dt, 1.0))
        ri = np.where(exact[:, None], rows[idx], rows[lo] + w[:, None] * (rows[idx] - rows[lo]))
        return np.where(exact, times[idx], g), ri

    def feed(self, times, rows):
        """Take the next chunk: ``times`` (n,) and ``rows`` (n, len(names)).

        Parameters
        ----------
        times : array_like, shape (n,)
            Communication points, increasing and after those of the chunks
            before [s].
        rows : array_like, shape (n, len(names))
            Values at ``times``, column ``j`` in the unit of ``names[j]``
            [unit of the column]; the figures assume SI (``P_load`` in W,
            ``E_harvested`` in J, ``v`` in m/s, ``x`` in m, accelerations in
            m/s^2, tire loads in N).
        """
        if not len(times):
            return
        t, y = self._grid(np.asarray(times, dtype=float), np.asarray(rows, dtype=float))
        if not len(t):
            return
        if self.first is None:
            self.first = (t[0], y[0].copy())
        self.last = (t[-1], y[-1].copy())
        self.n += len(t)
        if self._p_cols:
            p = y[:, self._p_cols]
            self._p_max = np.maximum(self._p_max, p.max(axis=0))
            self._psum_max = max(self._psum_max, float(p.sum(axis=1).max()))
            tp, pp = t, p
            if self._prev_u is not None:
                tp = np.concatenate([[self._prev_u[0]], t])
                pp = np.vstack([self._prev_u[1], p])
            if len(tp) > 1:
                self._p_int += (0.5 * (pp[1:] + pp[:-1]) * np.diff(tp)[:, None]).sum(axis=0)
            self._prev_u = (t[-1], p[-1].copy())
        if self._x_cols:
            self._x_max = np.maximum(self._x_max, np.abs(y[:, self._x_cols]).max(axis=0))
        n0 = int(np.searchsorted(t, self.t0 + self.settle))
        if n0 >= len(t):
            return
        ys = y[n0:]
        self._n_settled += len(ys)
        if self._rms_cols:
            sel = ys[:, self._rms_cols]
            self._sumsq += (sel * sel).sum(axis=0)
        for name, f in self._wk.items():
            aw = f(ys[:, self.body[name]])
            self._wk_sumsq[name] += float(np.einsum("i,i->", aw, aw))

    def _rms(self, col):
        if col is None or not self._n_settled:
            return float("nan")
        return float(math.sqrt(self._sumsq[self._rms_cols.index(col)] / self._n_settled))

    def summary(self, steps="", ledger=None, system="", wall_time=None, parameters=None,
                static_load=None, partial=None):
        """The :class:`Summary` of what was fed.

        Parameters
        ----------
        steps : str
            What the run's steps were (one line of the summary).
        ledger : shockfmu.cosim.ledger.LedgerReport or None
            The run's energy ledger.
        system : str
            System name.
        wall_time : float or None
            Wall time of the run [s].
        parameters : dict or None
            Component -> parameter start values, handed to a ``static_load`` rule.
        static_load : float, dict or callable, optional
            Static tire load [N], as for :func:`summarize`.
        partial : str or None
            Why the run ended early, ``None`` for a complete run.

        Returns
        -------
        Summary
            The figures.
        """
        n = self.n
        T = float(self.last[0] - self.first[0]) if n else 0.0
        absorbers = {}
        p_total = 0.0
        for k, (comp, m) in enumerate(self.absorbers.items()):
            if m["E_harvested"] is not None and T > 0:
                j = m["E_harvested"]
                p_avg = float(self.last[1][j] - self.first[1][j]) / T
            else:
                p_avg = float(self._p_int[k] / T) if T > 0 else float("nan")
            x_peak = float("nan")
            if m["x"] is not None and n:
                x_peak = float(self._x_max[self._x_cols.index(m["x"])])
            absorbers[comp] = {
                "P_avg": p_avg,
                "P_peak": float(self._p_max[k]) if n else float("nan"),
                "v_rms": self._rms(m["v"]),
                "x_rms": self._rms(m["x"]),
                "x_peak": x_peak,
            }
            p_total += p_avg
        a_w = {}
        if n >= 2:
            for name in self._wk:
                a_w[name] = (math.sqrt(self._wk_sumsq[name] / self._n_settled)
                             if self._n_settled else float("nan"))
        tire = {}
        parameters = parameters or {}
        for name, col in self.tires.items():
            comp, _, var = name.partition(".")
            if isinstance(static_load, dict):
                W = static_load.get(comp)
            elif callable(static_load):
                W = static_load(comp, var, parameters.get(comp, {}))
            elif static_load is not None:
                W = float(static_load)
            else:
                W = None
            r = self._rms(col)
            tire[name] = r / W if W else None
        return Summary(duration=T, absorbers=absorbers, P_avg_total=p_total,
                       P_peak_total=self._psum_max if absorbers and n else 0.0,
                       a_w=a_w, tire_load=tire, steps=steps, ledger=ledger,
                       system=system, wall_time=wall_time, partial=partial)


class Envelope:
    """Minimum and maximum of every column in ``buckets`` equal time slices, for plots.

    A line through each slice's minimum and maximum draws what the full
    signal draws at the resolution of a plot, from a fixed amount of memory.

    Parameters
    ----------
    ncols : int
    t0, t1 : float
        Time span [s] the slices cover.
    buckets : int
    """

    def __init__(self, ncols, t0, t1, buckets=1000):
        self.t0 = float(t0)
        self.width = max(float(t1) - self.t0, 1e-300) / buckets
        self.B = int(buckets)
        self.lo = np.full((self.B, ncols), np.inf)
        self.hi = np.full((self.B, ncols), -np.inf)
        self.t = np.full(self.B, np.nan)
        self.t_last = self.t0

    @property
    def span(self):
        """``(first, last)`` time fed [s]."""
        return self.t0, self.t_last

    def feed(self, times, rows):
        """Take the next chunk (times increasing).

        Parameters
        ----------
        times : array_like, shape (n,)
            Communication points, increasing and after those fed before [s].
        rows : ndarray, shape (n, ncols)
            Values at ``times`` [unit of each column].
        """
        if not len(times):
            return
        b = np.clip(((np.asarray(times) - self.t0) / self.width).astype(np.int64), 0, self.B - 1)
        starts = np.flatnonzero(np.r_[True, b[1:] != b[:-1]])
        ub = b[starts]
        self.lo[ub] = np.minimum(self.lo[ub], np.minimum.reduceat(rows, starts, axis=0))
        self.hi[ub] = np.maximum(self.hi[ub], np.maximum.reduceat(rows, starts, axis=0))
        fresh = np.isnan(self.t[ub])
        self.t[ub[fresh]] = np.asarray(times)[starts[fresh]]
        self.t_last = float(times[-1])

    def series(self):
        """``(t, y)``: two points per filled slice, ``y`` of shape ``(2 m, ncols)``.

        Returns
        -------
        t : ndarray, shape (2 m,)
            The first time fed in each of the ``m`` filled slices, twice [s].
        y : ndarray, shape (2 m, ncols)
            Per slice its minimum then its maximum of every column [unit of the
            column].
        """
        used = ~np.isnan(self.t)
        t = np.repeat(self.t[used], 2)
        y = np.empty((len(t), self.lo.shape[1]))
        y[0::2], y[1::2] = self.lo[used], self.hi[used]
        return t, y


class Recorder:
    """Receives a run's communication points in chunks; keeps, writes and summarises them.

    Parameters
    ----------
    keep : bool
        Keep every point in memory (the :class:`Result` then has the arrays).
    csv : path-like, optional
        Write the points to this CSV file while the run goes on
        (:class:`CsvWriter`; call :meth:`close` to put it in place).
    csv_every : int
        Thinning of the CSV (every ``csv_every``-th point and the last one).
    settle : float
        Seconds at the start left out of the RMS figures of the summary.
    envelope : int
        Time slices of the plot envelope (0: none).
    chunk_rows : int
        Points the master collects before it hands them over.

    Notes
    -----
    The master calls :meth:`begin`, then :meth:`write` with each chunk of
    output rows; the recorder adds the connected inputs (``factor * output
    + offset``) as columns, so every consumer sees the same table.
    """

    def __init__(self, keep=True, csv=None, csv_every=1, settle=0.0, envelope=1000,
                 chunk_rows=4096):
        self.keep = bool(keep)
        self.csv_path = Path(csv) if csv is not None else None
        self.csv_every = _positive_int(csv_every, "csv_every")
        settle = float(settle)
        if not (math.isfinite(settle) and settle >= 0.0):
            raise ParameterError(f"settle = {settle!r} s: must be a finite number >= 0")
        self.settle = settle
        self.envelope_buckets = int(envelope)
        self.chunk_rows = _positive_int(chunk_rows, "chunk_rows")
        self.csv = None
        self.accumulator = None
        self.envelope = None
        self._times, self._rows = [], []
        self.count = 0
        self.first = self.last = None
        self.seconds = 0.0  # wall time spent in write() [s]

    def begin(self, names, units, inputs, t0, t_end, h):
        """Start a run.

        Parameters
        ----------
        names : list of str
            The output columns of the rows the master will write.
        units : list
            Their units.
        inputs : list of (str, int, float, float, str or None)
            Connected inputs: name, column of the source output, factor [unit
            of the input per unit of the output], offset [unit of the input]
            (``input = factor * output + offset``), unit symbol. An input
            whose name is already an output column adds nothing.
        t0, t_end : float
            Start and stop time [s].
        h : float
            Step of the uniform grid of the summary [s].
        """
        self.n_out = len(names)
        extra = {}
        for name, J, f, o, unit in inputs:
            if name not in names:
                extra[name] = (J, f, o, unit)
        self.names = list(names) + list(extra)
        self.units = dict(zip(names, units))
        self.units.update({n: e[3] for n, e in extra.items()})
        self._inputs = [(self.n_out + i, J, f, o) for i, (J, f, o, _u) in
                        enumerate(extra.values())]
        self.t0, self.t_end = float(t0), float(t_end)
        self.accumulator = SummaryAccumulator(self.names, t0, h, self.settle)
        if self.envelope_buckets:
            self.envelope = Envelope(len(self.names), t0, t_end, self.envelope_buckets)
        if self.csv_path is not None:
            self.csv = CsvWriter(self.csv_path, self.names, self.units, self.csv_every)
        self._times, self._rows = [], []
        self.count = 0
        self.first = self.last = None

    def write(self, times, rows):
        """Take ``rows`` (shape ``(n, len(names))`` of :meth:`begin`) at ``times``.

        The connected inputs are added as columns, then the full rows go to
        what keeps, writes and summarises them.

        Parameters
        ----------
        times : array_like, shape (n,)
            Communication points [s].
        rows : ndarray, shape (n, len(names))
            Output values at ``times``, in the order of ``names`` of
            :meth:`begin` [unit of each output, as in ``units``].
        """
        n = len(times)
        if not n:
            return
        start = _time.perf_counter()
        full = np.empty((n, len(self.names)))
        full[:, :self.n_out] = rows
        for j, J, f, o in self._inputs:
            full[:, j] = f * full[:, J] + o
        times = np.array(times, dtype=float)
        if self.first is None:
            self.first = full[0].copy()
        self.last = full[-1].copy()
        self.count += n
        if self.keep:
            self._times.append(times)
            self._rows.append(full)
        if self.csv is not None:
            self.csv.write(times, full)
        self.accumulator.feed(times, full)
        if self.envelope is not None:
            self.envelope.feed(times, full)
        self.seconds += _time.perf_counter() - start

    def first_last(self):
        """Name -> array of the first and last recorded value (for the energy ledger).

        Returns
        -------
        dict of str to ndarray
            ``"component.variable"`` -> ``[first, last]`` value [unit of the
            signal, as in ``units``]; empty before the first :meth:`write`.
        """
        if self.first is None:
            return {}
        return {n: np.array([self.first[j], self.last[j]]) for j, n in enumerate(self.names)}

    def arrays(self):
        """``(time, values)`` of what was kept (empty when ``keep`` is false).

        Returns
        -------
        time : ndarray
            Every communication point received [s].
        values : dict of str to ndarray
            ``"component.variable"`` -> one value per time [unit of the
            signal, as in ``units``].
        """
        if not self.keep or not self._times:
            return np.zeros(0), {}
        if len(self._times) > 1:
            self._times = [np.concatenate(self._times)]
            self._rows = [np.concatenate(self._rows)]
        t, rows = self._times[0], self._rows[0]
        return t, {n: rows[:, j] for j, n in enumerate(self.names)}

    def close(self):
        """Put the CSV file in place (if any); returns its path or ``None``.

        Returns
        -------
        pathlib.Path or None
            The CSV file, ``None`` when the recorder writes none.
        """
        return self.csv.close() if self.csv is not None else None

    def discard(self):
        """Drop the unfinished CSV file (if any)."""
        if self.csv is not None:
            self.csv.discard()


def _steps_text(result):
    steps = f"{result.algorithm}, {result.accepted_steps} accepted"
    if result.algorithm == "adaptive":
        steps += f" / {result.rejected_steps} rejected steps"
    else:
        steps += f" steps of {result.step:g} s"
    stats = result.loop_stats or {}
    if "coupling_evaluations" in stats:
        steps += (f"; implicit coupling, {stats['coupling_evaluations']} evaluations, "
                  f"{stats['coupling_unconverged']} steps without a fixed point stepped "
                  "explicitly")
    if stats.get("extrapolation_held"):
        steps += (f"; {stats['extrapolation_held']} extrapolated inputs beyond their declared "
                  "range held at the source's value")
    rough = stats.get("extrapolation_rough")
    if rough:
        steps += (f"; extrapolation {result.extrapolation} predicted {', '.join(rough)} worse "
                  "than holding the value (a straight line missed "
                  + ", ".join(f"{r:.2f}" for r in rough.values())
                  + " times the change over a step)")
    if stats.get("adaptive_jumps"):
        steps += (f"; {stats['adaptive_jumps']} steps accepted at the smallest step across a "
                  "jump")
    return steps


def summarize(result, settle=None, static_load=None):
    """Compute the :class:`Summary` of a :class:`Result`.

    Parameters
    ----------
    result : Result
        The run.
    settle : float, optional
        Time at the start left out of the RMS figures (transients) [s];
        default 0, or the recorder's for a run whose signals were not kept.
    static_load : float, dict or callable, optional
        Static load of the tires [N]: one value, a dict vehicle component ->
        load [N], or a rule ``static_load(component, variable, parameters)``
        returning the load [N] of the tire whose dynamic force is output
        ``variable`` of ``component`` (``parameters``: that component's start
        values), or ``None`` when it does not know it
        (:func:`shockfmu.scenarios.vehicles.static_tire_load` knows the
        shipped vehicles). Without one, the tire-load ratios are ``None``.

    Returns
    -------
    Summary

    Raises
    ------
    ParameterError
        For a negative or non-finite ``settle``, or a ``settle`` other than
        the recorder's when the signals were not kept.
    """
    meta = dict(steps=_steps_text(result), ledger=result.ledger, system=result.system,
                wall_time=result.wall_time, parameters=result.parameters,
                static_load=static_load, partial=result.partial)
    rec = result.recording
    if not result.values and rec is not None and rec.accumulator is not None:
        if settle is not None and float(settle) != rec.settle:
            raise ParameterError(
                f"settle = {settle!r} s: this run's signals were not kept; its summary was "
                f"computed with settle = {rec.settle:g} s while it ran")
        return rec.accumulator.summary(**meta)
    names = result.names
    t = np.asarray(result.time, dtype=float)
    t0 = float(t[0]) if len(t) else 0.0
    acc = SummaryAccumulator(names, t0, _uniform_step(result.algorithm, result.step),
                             0.0 if settle is None else settle)
    if len(t):
        acc.feed(t, np.column_stack([np.asarray(result.values[n], dtype=float)
                                     for n in names]) if names else np.zeros((len(t), 0)))
    return acc.summary(**meta)


def _plot_data(result):
    rec = result.recording
    if not result.values and rec is not None and rec.envelope is not None:
        t, y = rec.envelope.series()
        return t, {n: y[:, j] for j, n in enumerate(rec.names)}, rec.envelope.span
    names = result.names
    t = np.asarray(result.time, dtype=float)
    if not len(t):
        return t, {n: np.zeros(0) for n in names}, None
    env = Envelope(len(names), t[0], t[-1])
    env.feed(t, np.column_stack([result.values[n] for n in names]))
    te, y = env.series()
    return te, {n: y[:, j] for j, n in enumerate(names)}, env.span


#: Line colours of the plots (matplotlib's default cycle).
_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40))


def _nice_ticks(lo, hi, n=5):
    """About ``n`` round tick values (1, 2, 2.5 or 5 times a power of ten) in [lo, hi]."""
    span = hi - lo
    if not (math.isfinite(span) and span > 0):
        return [lo]
    raw = span / n
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw)
    k0, k1 = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
    return [k * step for k in range(k0, k1 + 1)]


def _tick_label(x, step):
    """Tick text with as many decimals as the tick step needs (0.025 -> 3)."""
    if x == 0:
        return "0"
    if abs(x) >= 1e5 or abs(x) < 1e-3:
        return f"{x:.3g}"
    decimals = 0
    while decimals < 12 and abs(round(step, decimals) - step) > 1e-9 * step:
        decimals += 1
    return f"{x:.{decimals}f}"


def _render_png(path, title, panels, t, span=None, xlabel="time [s]", width=990, scale=1):
    """Draw stacked line panels into a PNG file with Pillow.

    Drawn at ``scale`` times the size and reduced (anti-aliasing).  Each panel
    is ``(y label, [(name, y array), ...])`` over the common ``t``; ``span``
    is the time axis' ``(start, end)`` (default: that of ``t``).
    """
    from PIL import Image, ImageDraw, ImageFont

    S = scale
    n = max(len(panels), 1)
    panel_h, top, bottom, left, right, gap = 190, 40, 55, 105, 15, 16
    height = top + n * panel_h + (n - 1) * gap + bottom
    img = Image.new("RGB", (width * S, height * S), "white")
    d = ImageDraw.Draw(img)

    def font(px):
        try:
            return ImageFont.load_default(size=px * S)
        except TypeError:  # Pillow < 10.1: the fixed bitmap font
            return ImageFont.load_default()

    f_tick, f_label, f_title = font(11), font(10), font(13)
    black, grey = (0, 0, 0), (225, 225, 225)
    t = np.asarray(t, dtype=float)
    finite_t = t[np.isfinite(t)]
    t0, t1 = (float(finite_t.min()), float(finite_t.max())) if len(finite_t) else (0.0, 1.0)
    if span is not None:
        t0, t1 = min(t0, span[0]), max(t1, span[1])
    if t1 <= t0:
        t1 = t0 + 1.0
    xt = _nice_ticks(t0, t1, 7)
    x0, x1 = left * S, (width - right) * S

    def X(v):
        return x0 + (np.asarray(v) - t0) / (t1 - t0) * (x1 - x0)

    tw = d.textlength(title, font=f_title)
    d.text(((width * S - tw) / 2, 12 * S), title, fill=black, font=f_title)
    for k, (label, series) in enumerate(panels):
        y0 = (top + k * (panel_h + gap)) * S
        y1 = y0 + panel_h * S
        vals = [np.asarray(y, dtype=float) for _name, y in series]
        fin = np.concatenate([v[np.isfinite(v)] for v in vals]) if vals else np.zeros(0)
        lo, hi = (float(fin.min()), float(fin.max())) if len(fin) else (-1.0, 1.0)
        if hi <= lo:
            lo, hi = lo - 1.0, hi + 1.0
        pad = 0.05 * (hi - lo)
        lo, hi = lo - pad, hi + pad

        def Y(v, lo=lo, hi=hi, y0=y0, y1=y1):
            return y1 - (np.asarray(v) - lo) / (hi - lo) * (y1 - y0)

        yt = _nice_ticks(lo, hi, 6)
        ystep = yt[1] - yt[0] if len(yt) > 1 else 1.0
        widest = 0.0
        for v in xt:
            d.line([(X(v), y0), (X(v), y1)], fill=grey, width=S)
        for v in yt:
            y = float(Y(v))
            d.line([(x0, y), (x1, y)], fill=grey, width=S)
            d.line([(x0 - 4 * S, y), (x0, y)], fill=black, width=S)
            text = _tick_label(v, ystep)
            tw = d.textlength(text, font=f_tick)
            widest = max(widest, tw)
            d.text((x0 - 7 * S - tw, y - 7 * S), text, fill=black, font=f_tick)
        for j, ((name, _y), v) in enumerate(zip(series, vals)):
            ok = np.isfinite(v) & np.isfinite(t)
            xs, ys = X(t), Y(np.where(ok, v, 0.0))
            # one polyline per run of finite values
            edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(np.int8), 0]))
            for a, b in zip(edges[::2], edges[1::2]):
                pts = np.column_stack([xs[a:b], ys[a:b]]).ravel().tolist()
                if len(pts) >= 4:
                    d.line(pts, fill=_COLORS[j % len(_COLORS)], width=S)
                elif len(pts) == 2:
                    d.point(pts, fill=_COLORS[j % len(_COLORS)])
        # legend, upper right, on a white box
        names = [name for name, _y in series]
        lw = max(d.textlength(name, font=f_label) for name in names) if names else 0
        d.rectangle([x1 - lw - 40 * S, y0 + 3 * S, x1 - 3 * S, y0 + (7 + 15 * len(names)) * S],
                    fill="white", outline=(200, 200, 200), width=S)
        for j, name in enumerate(names):
            ly = y0 + (6 + 15 * j) * S
            tw = d.textlength(name, font=f_label)
            lx = x1 - 8 * S - tw
            d.line([(lx - 26 * S, ly + 7 * S), (lx - 6 * S, ly + 7 * S)],
                   fill=_COLORS[j % len(_COLORS)], width=2 * S)
            d.text((lx, ly), name, fill=black, font=f_label)
        d.rectangle([x0, y0, x1, y1], outline=black, width=S)
        # y label, turned a quarter
        tw = int(d.textlength(label, font=f_label)) + 2 * S
        lab = Image.new("RGB", (tw, 16 * S), "white")
        ImageDraw.Draw(lab).text((S, 0), label, fill=black, font=f_label)
        lab = lab.rotate(90, expand=True)
        img.paste(lab, (max(0, int(x0 - 12 * S - widest - lab.width)),
                        int((y0 + y1) / 2 - lab.height / 2)))
    yb = (top + n * panel_h + (n - 1) * gap) * S
    for v in xt:
        x = float(X(v))
        d.line([(x, yb), (x, yb + 4 * S)], fill=black, width=S)
        text = _tick_label(v, xt[1] - xt[0] if len(xt) > 1 else 1.0)
        tw = d.textlength(text, font=f_tick)
        d.text((x - tw / 2, yb + 7 * S), text, fill=black, font=f_tick)
    tw = d.textlength(xlabel, font=f_label)
    d.text(((x0 + x1) / 2 - tw / 2, yb + 27 * S), xlabel, fill=black, font=f_label)
    if S > 1:
        img = img.reduce(S)
    img.save(path, format="PNG", compress_level=1)


def plot_result(result, out_dir, prefix="cosim"):
    """Plot the main signals as a PNG file.

    Each signal is drawn as its minimum/maximum envelope over 1000 time
    slices (:class:`Envelope`), which is what a full-resolution line shows
    at this size.  The panels are drawn with Pillow (lines, ticks, labels,
    legend): importing and starting matplotlib would cost more than half a
    second, about as much as the rest of a default run after its loop.
    The file is written to a temporary name in ``out_dir`` and renamed.

    Parameters
    ----------
    result : Result
        The run; when its recorder did not keep the signals, the recorder's
        envelope is drawn.
    out_dir : path-like
        Directory for the files (created).
    prefix : str
        File name prefix.

    Returns
    -------
    dict
        ``{"signals": Path}``: road and body acceleration, absorber velocity
        and force, harvested power, suspension travel and tire load.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t, v, span = _plot_data(result)

    def pick(suffixes):
        return [n for n in v if n.rpartition(".")[2] in suffixes]

    panels = [
        ("road height [m]", pick(("z_r",))[:4]),
        ("body acceleration [m/s^2]", pick(BODY_ACCELERATIONS)[:4]),
        ("absorber force [N]", [n for n in pick(("F",)) if f"{n[:-2]}.P_load" in v][:4]),
        ("harvested power [W]", pick(("P_load",))[:4]),
        ("suspension travel [m]", [n for n in pick(("x",)) if f"{n[:-2]}.P_load" in v][:4]),
        ("dynamic tire load [N]",
         [n for n in v if n.rpartition(".")[2].startswith("F_tire_dyn")][:4]),
    ]
    panels = [(label, [(n, v[n]) for n in names]) for label, names in panels if names]
    title = f"{result.system}: {result.algorithm}, h = {result.step:g} s"
    if result.partial:
        title += f" (partial: {result.partial.partition(';')[0]})"
    path = out_dir / f"{prefix}_signals.png"
    with replaced_atomically(path) as tmp:
        _render_png(tmp, title, panels, t, span)
    return {"signals": path}


class ProgressBar:
    """A progress bar on stderr that appears only for long runs.

    On a terminal it is one line, redrawn in place at most every 0.2 s; in a file
    or a pipe (a batch job's log) it is a line of its own every ``every`` seconds
    and at the end, so that the log reads as a record, not as one line of redraws.

    Parameters
    ----------
    t0, t1 : float
        Start and end of the simulated interval [s].
    enabled : bool
        False: never draw.
    delay : float
        Wall-clock seconds before the bar is first drawn.
    stream : file, optional
        Default ``sys.stderr``.
    width : int
        Characters of the bar.
    every : float
        Wall-clock seconds between lines when ``stream`` is not a terminal.
    clock : callable, optional
        Wall clock [s]; default ``time.perf_counter``.
    """

    def __init__(self, t0, t1, enabled=True, delay=2.0, stream=None, width=30, every=10.0,
                 clock=None):
        self.t0, self.t1 = float(t0), float(t1)
        self.enabled = enabled
        self.delay = delay
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.width = width
        self.every = 0.2 if self.tty else every
        self.clock = clock if clock is not None else _time.perf_counter
        self.start = self.clock()
        self.last = -math.inf
        self.drawn = False
        self.t = self.drawn_t = self.t0

    def update(self, t):
        """Report that the simulation reached time ``t``.

        The bar is drawn only after ``delay`` wall-clock seconds and then at
        most every 0.2 s on a terminal, every ``every`` s elsewhere.

        Parameters
        ----------
        t : float
            Simulated time reached [s].
        """
        self.t = t
        if not self.enabled:
            return
        now = self.clock()
        if now - self.start < self.delay or now - self.last < self.every:
            return
        self._draw(now, t)

    def _draw(self, now, t):
        self.last, self.drawn_t = now, t
        frac = min(1.0, max(0.0, (t - self.t0) / (self.t1 - self.t0)))
        n = int(round(frac * self.width))
        elapsed = now - self.start
        eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
        bar = "#" * n + "-" * (self.width - n)
        text = (f"[{bar}] {100 * frac:5.1f}%  t = {t:.4g} / {self.t1:.4g} s  "
                f"elapsed {elapsed:.0f} s  eta {eta:.0f} s")
        self.stream.write(f"\r{text} " if self.tty else text + "\n")
        self.stream.flush()
        self.drawn = True

    def close(self):
        """End the bar, if it was drawn, with the time last reported."""
        if not self.drawn:
            return
        if self.drawn_t != self.t:
            self._draw(self.clock(), self.t)
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
        self.drawn = False
