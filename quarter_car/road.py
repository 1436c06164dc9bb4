"""Road profiles under a tire: ISO 8608 random roads, sine, bump/pothole, measured CSV.

Standard library only (this module runs inside an FMU).

Symbols
-------
s = V t + x_offset : distance travelled by the tire [m]
n : spatial frequency [cycle/m]; n0 = 0.1 cycle/m
Gd(n) = Gd(n0) (n / n0)^-w : one-sided displacement PSD [m^3] (ISO 8608, w = 2)
Gd(n0) = 16e-6 * 4^k m^3 for class k = 0 (A) ... 7 (H): the geometric means
    of the ISO 8608 class limits (A 16, B 64, C 256, D 1024, E 4096,
    F 16384, G 65536, H 262144 x 1e-6 m^3)

Kinds (parameter ``kind``)
--------------------------
0 flat
    ``z_r = 0``.
1 ISO 8608 random road
    Harmonic superposition on the periodic grid ``n_k = k / L`` inside the
    band ``1/wavelength_max <= n <= 1/wavelength_min`` (ISO 8608's
    0.011 ... 2.83 cycle/m by default), with deterministic amplitudes
    ``A_k = sqrt(2 Gd(n_k) / L)`` and phases drawn from ``seed``. The sum is
    evaluated once on a grid of step ``dx`` by an FFT (period ``L``, the next
    power of two of ``road_length / dx`` points) and interpolated linearly;
    the amplitudes are divided by ``sinc(n dx)^2`` so that the interpolated
    profile, not only the grid samples, has the ISO spectrum. Gd(n0) scales
    the unit-level table, so classes differ by exactly 4x in power and the
    profile is a pure function of ``(seed, road_class, V, t)``.
    ``fade_in > 0`` ramps the profile in smoothly over the first ``fade_in``
    metres (and keeps it 0 for ``s < 0``).
2 sine
    ``z_r = A sin(2 pi f t_s)`` with ``t_s = t + x_offset / V`` (temporal
    frequency ``sine_frequency`` [Hz]).
3 bump (``bump_height > 0``) or pothole (``< 0``)
    One-minus-cosine of length ``bump_length`` starting at
    ``s = bump_position``: ``z_r = H/2 (1 - cos(2 pi (s - s_b) / L_b))``.
4 measured profile (CSV)
    Two columns, ``csv_axis = 0``: time [s] and height, ``csv_axis = 1``:
    distance [m] and height; the height is multiplied by ``csv_scale`` (e.g.
    1e-3 for mm). Linear interpolation, end values held outside the record.
    Separators: comma, semicolon, tab or blanks; lines before the first two
    numbers (a header) and ``#`` comments are skipped. A unit in the header
    (``distance [m],height [mm]``, ``time [ms]``) scales its column to SI; one
    that contradicts ``csv_axis``, or a height unit with ``csv_scale != 1``,
    is refused. The path is the string parameter ``profile_file``.

Outputs are ``z_r`` [m] and ``dz_r`` [m/s] at the unit's time; both are pure
functions of the parameters and ``t``, so the only state is ``t``.
"""

import bisect
import cmath
import math
import random

from shockfmu.errors import DataError, ParameterError
from shockfmu.physics.constants import MPH
from shockfmu.physics.unit import PortedUnit, Var, check_parameters
from shockfmu.tables import factor_to_si, header_names, read_rows, scale_of, to_float

N0 = 0.1  # reference spatial frequency [cycle/m]
GD0_A = 16e-6  # Gd(n0) of class A [m^3]
CLASSES = "ABCDEFGH"
FLAT, ISO8608, SINE, BUMP, CSV = range(5)
KINDS = {"flat": FLAT, "iso8608": ISO8608, "sine": SINE, "bump": BUMP, "csv": CSV}


def iso_gd0(road_class):
    """Gd(n0) [m^3] of an ISO 8608 class.

    Parameters
    ----------
    road_class : int or str
        0 ... 7 or ``"A"`` ... ``"H"``.

    Returns
    -------
    float
        Displacement PSD at ``n0 = 0.1 cycle/m`` [m^3].

    Examples
    --------
    >>> [round(iso_gd0(c) * 1e6) for c in "ABCD"]
    [16, 64, 256, 1024]
    """
    if isinstance(road_class, str):
        k = CLASSES.index(road_class.upper())
    else:
        k = int(road_class)
    if not 0 <= k <= 7:
        raise ParameterError(f"road_class = {road_class!r}: must be 0 (A) ... 7 (H)")
    return GD0_A * 4.0 ** k


def _fft(a):
    """Radix-2 FFT ``A_j = sum_k a_k exp(-2 pi i j k / N)``; ``len(a)`` a power of 2.

    Each stage is vectorised over list slices, across blocks while there are
    more blocks than twiddles and within blocks afterwards.
    """
    n = len(a)
    perm = [0]
    while len(perm) < n:
        perm = [2 * p for p in perm] + [2 * p + 1 for p in perm]
    a = [a[p] for p in perm]
    length = 2
    while length <= n:
        half = length >> 1
        if half < n // length:
            for k in range(half):
                w = cmath.exp(-2j * math.pi * k / length)
                lo = a[k::length]
                hi = [x * w for x in a[k + half::length]]
                a[k::length] = [x + y for x, y in zip(lo, hi)]
                a[k + half::length] = [x - y for x, y in zip(lo, hi)]
        else:
            tw = [cmath.exp(-2j * math.pi * k / length) for k in range(half)]
            for start in range(0, n, length):
                lo = a[start:start + half]
                hi = [x * w for x, w in zip(a[start + half:start + length], tw)]
                a[start:start + half] = [x + y for x, y in zip(lo, hi)]
                a[start + half:start + length] = [x - y for x, y in zip(lo, hi)]
        length <<= 1
    return a


def harmonic_sum(c):
    """Real samples ``z_j = Re sum_k c_k exp(-2 pi i j k / N)``, ``j < N = 2 len(c)``.

    Parameters
    ----------
    c : list of complex
        Coefficients of the harmonics ``k = 0 ... N/2 - 1`` (``c[0]`` is ignored).

    Returns
    -------
    list of float
        ``N`` samples [unit of c].

    Notes
    -----
    The real signal is the inverse DFT of the Hermitian spectrum
    ``H_k = conj(c_k)/2``, ``H_{N-k} = c_k/2``; packing its even and odd
    samples into one complex sequence ``w_m = z_2m + i z_2m+1`` needs a
    single complex FFT of length ``N/2``.

    Examples
    --------
    >>> z = harmonic_sum([0j, 1 + 0j, 0j, 0j])        # cos(2 pi j / 8)
    >>> [round(v, 12) + 0.0 for v in z[:3]]
    [1.0, 0.707106781187, 0.0]
    """
    M = len(c)
    N = 2 * M
    Wc = [0j] * M
    for k in range(1, M):
        ck = c[k].conjugate()
        cm = c[M - k]
        Wc[k] = (0.5 * ((ck + cm) + 1j * cmath.exp(2j * math.pi * k / N) * (ck - cm))).conjugate()
    w = _fft(Wc)
    z = [0.0] * N
    z[0::2] = [x.real for x in w]
    z[1::2] = [-x.imag for x in w]
    return z


_TABLES = {}


def unit_table(seed, n_points, dx, n_lo, n_hi, w):
    """Heights of the unit-level random road (``Gd(n0) = 1 m^3``) on the grid ``j dx``.

    Parameters
    ----------
    seed : int
        Seed of the phases (``random.Random(seed)``: the same in every
        Python version).
    n_points : int
        Grid points per period (power of two); period ``L = n_points dx``.
    dx : float
        Grid step [m].
    n_lo, n_hi : float
        Band [cycle/m].
    w : float
        Waviness (ISO 8608: 2) [-].

    Returns
    -------
    list of float
        ``n_points + 1`` heights [m] (the last repeats the first, for the
        interpolation across the period).
    """
    key = (seed, n_points, dx, n_lo, n_hi, w)
    tab = _TABLES.get(key)
    if tab is not None:
        return tab
    L = n_points * dx
    rng = random.Random(seed)
    # One phase per harmonic, drawn for every harmonic whether or not it is in
    # the band, so that changing the band keeps the phases of the others.
    half = n_points // 2
    phases = [2.0 * math.pi * rng.random() for _ in range(half)]
    coef = [0j] * half
    dn = 1.0 / L
    for k in range(1, half):
        n = k * dn
        if n < n_lo or n > n_hi:
            continue
        amp = math.sqrt(2.0 * (n / N0) ** (-w) * dn)
        xs = math.pi * n * dx
        sinc = math.sin(xs) / xs
        amp /= sinc * sinc  # undo the linear interpolation's attenuation
        # z_j = sum A cos(2 pi k j / N + phi) = Re sum c_k exp(-2 pi i k j / N)
        coef[k] = amp * cmath.exp(-1j * phases[k])
    tab = harmonic_sum(coef)
    tab.append(tab[0])
    if len(_TABLES) > 8:
        _TABLES.clear()
    _TABLES[key] = tab
    return tab


def read_profile_csv(path, scale=1.0, axis="s"):
    """Read a two-column profile (abscissa, height) from a CSV file.

    The first two cells of every line, split at the file's delimiter (``,``, ``;``
    or a tab: :mod:`shockfmu.tables`, with a decimal comma after ``;`` or a tab)
    or at blanks. Lines before the first numeric one (a header) and comment lines
    (``#``) are passed over; after it, every line must hold two numbers.

    A unit in the header's first two cells (``distance [m]``, ``time [ms]``,
    ``height [mm]``) scales the column to SI: the abscissa's must be one of
    ``axis``'s, the height's a length. ``scale`` then multiplies the heights in
    metres; with a header that gives the height in another unit than metres it
    must be 1 (it would scale them twice).

    Parameters
    ----------
    path : str
        File path.
    scale : float
        Factor applied to the heights [-].
    axis : str
        SI unit of the abscissa: ``"s"`` (time, ``csv_axis = 0``) or ``"m"``
        (distance, ``csv_axis = 1``).

    Returns
    -------
    (list of float, list of float)
        Abscissae (strictly increasing) [axis] and heights [m, times scale].

    Raises
    ------
    DataError
        When the file has fewer than two rows, a line after the first numeric one
        does not hold two numbers, the abscissa does not increase, or the header's
        units are not the columns' (naming the unit and the parameter to change).
    """
    xs = []
    zs = []
    try:
        numbers, rows, delimiter = read_rows(path)
    except OSError as exc:
        raise DataError(f"profile_file = {path!r}: cannot be read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise DataError(f"profile_file = {path!r}: not UTF-8 text") from None
    comma = delimiter != ","
    header = None  # (line number, cells) of the last line before the data
    for lineno, cells in zip(numbers, rows):
        fields = cells[0].split() if len(cells) == 1 else cells
        try:
            a = to_float(fields[0], comma)
            b = to_float(fields[1], comma)
        except (ValueError, IndexError):
            if not xs:
                header = (lineno, cells)  # (header_names splits one cell at its blanks)
                continue
            raise DataError(f"{path}:{lineno}: {' '.join(fields)!r} does not hold two "
                            "numbers (abscissa, height)") from None
        if not xs:
            k_axis, k_height = _header_factors(path, header, axis, scale)
        a *= k_axis
        if not (math.isfinite(a) and math.isfinite(b)):
            raise DataError(f"{path}:{lineno}: non-finite value")
        if xs and not a > xs[-1]:
            raise DataError(f"{path}:{lineno}: abscissa {a:g} does not increase "
                            f"(previous {xs[-1]:g})")
        xs.append(a)
        zs.append(b * k_height)
    if len(xs) < 2:
        raise DataError(f"profile_file = {path!r}: needs at least two numeric rows")
    return xs, zs


_AXES = {"s": ("a time", "time [s]", 0), "m": ("a distance", "distance [m]", 1)}


def _header_factors(path, header, axis, scale):
    """Factors to SI of the abscissa and of the heights (``scale`` included) from the header."""
    if header is None:
        return 1.0, scale
    lineno, cells = header
    named = header_names(cells)[:2]
    k = [1.0, 1.0]
    for j, (name, unit) in enumerate(named):
        si = axis if j == 0 else "m"
        if j == 0 and scale_of(unit, si) is None:
            other = "m" if axis == "s" else "s"
            if scale_of(unit, other) is not None:
                what, _, _ = _AXES[other]
                _, reads, n = _AXES[axis]
                raise DataError(
                    f"{path}:{lineno}: column {name!r} is in {unit!r}, {what}, but csv_axis "
                    f"= {n} reads the first column as {reads}; set csv_axis = {1 - n}")
        try:
            k[j] = factor_to_si(unit, si)
        except ValueError as exc:
            raise DataError(f"{path}:{lineno}, column {name!r}: {exc}") from None
        if j == 1 and k[j] != 1.0 and scale != 1.0:
            raise DataError(
                f"{path}:{lineno}: the header gives column {name!r} in {unit!r} (read as m) "
                f"and csv_scale = {scale:g} scales it again; set csv_scale = 1, or take the "
                "unit out of the header")
    return k[0], k[1] * scale


class RoadProfile(PortedUnit):
    """Road unit: height and rate of the road under one tire.

    Parameters
    ----------
    kind : int
        0 flat, 1 ISO 8608 random, 2 sine, 3 bump/pothole, 4 CSV (module docstring).
    V : float
        Vehicle speed [m/s].
    x_offset : float
        Position of this tire along the road [m]; ``-wheelbase`` for a rear
        tire on the same track as the front one.
    road_class : int
        ISO 8608 class 0 (A) ... 7 (H).
    seed : int
        Seed of the random phases (one seed per wheel track).
    waviness : float
        Exponent ``w`` of the PSD.
    wavelength_min, wavelength_max : float
        Band of the random road [m] (ISO 8608: 1/2.83 ... 1/0.011).
    dx : float
        Grid step of the random road [m].
    road_length : float
        Minimum period of the random road [m].
    fade_in : float
        Length of the smooth start of the random road [m].
    sine_amplitude, sine_frequency : float
        Sine road [m], [Hz].
    bump_height, bump_length, bump_position : float
        One-minus-cosine bump [m] (negative height: pothole).
    csv_axis : int
        0: the profile's first column is time [s]; 1: distance [m].
    csv_scale : float
        Factor on the CSV heights.
    profile_file : str
        Path of the CSV profile (string parameter).

    Examples
    --------
    >>> road = RoadProfile(kind=KINDS["bump"], V=10.0, bump_height=0.05,
    ...                    bump_length=1.0, bump_position=1.0)
    >>> road.step(0.0, 0.15) is None      # s = 1.5 m: top of the bump
    True
    >>> round(road.outputs[road.OUT.z_r], 12), round(road.outputs[road.OUT.dz_r], 9)
    (0.05, 0.0)
    """

    NAME = "road_profile"
    DESCRIPTION = "Road height under a tire: ISO 8608 random, sine, bump/pothole or measured CSV"
    PARAMETERS = (
        Var("kind", "1", "Profile kind: 0 flat, 1 ISO 8608 random, 2 sine, 3 bump/pothole, "
            "4 CSV replay", 1.0, min=0.0, max=4.0),
        Var("V", "m/s", "Vehicle speed", 60.0 * MPH, min=0.0),
        Var("x_offset", "m", "Position of the tire along the road (-wheelbase for a rear tire)",
            0.0),
        Var("road_class", "1", "ISO 8608 class: 0 A, 1 B, 2 C, 3 D, 4 E, 5 F, 6 G, 7 H", 2.0,
            min=0.0, max=7.0),
        Var("seed", "1", "Seed of the random phases (integer; one per wheel track)", 1.0,
            min=0.0),
        Var("waviness", "1", "Exponent w of the ISO 8608 PSD Gd(n0) (n/n0)^-w", 2.0,
            min=0.0, strict_min=True),
        Var("wavelength_min", "m", "Shortest wavelength of the random road (ISO 8608: 1/2.83)",
            1.0 / 2.83, min=0.0, strict_min=True),
        Var("wavelength_max", "m", "Longest wavelength of the random road (ISO 8608: 1/0.011)",
            1.0 / 0.011, min=0.0, strict_min=True),
        Var("dx", "m", "Grid step of the random road (linear interpolation between points)",
            0.05, min=0.0, strict_min=True),
        Var("road_length", "m", "Minimum period of the random road", 3000.0,
            min=0.0, strict_min=True),
        Var("fade_in", "m", "Length of the smooth start of the random road (0: none)", 0.0,
            min=0.0),
        Var("sine_amplitude", "m", "Amplitude of the sine road", 0.01),
        Var("sine_frequency", "Hz", "Frequency of the sine road", 1.0, min=0.0),
        Var("bump_height", "m", "Height of the bump (negative: pothole depth)", 0.05),
        Var("bump_length", "m", "Length of the bump along the road", 0.5,
            min=0.0, strict_min=True),
        Var("bump_position", "m", "Distance at which the bump starts", 5.0),
        Var("csv_axis", "1", "Abscissa of the CSV profile: 0 time [s], 1 distance [m]", 0.0,
            min=0.0, max=1.0),
        Var("csv_scale", "1", "Factor applied to the CSV heights in m (e.g. 1e-3 for mm "
            "without a unit in the header)", 1.0),
    )
    STRING_PARAMETERS = (
        ("profile_file", "Path of a CSV file with two columns: time [s] or distance [m], "
         "and height (kind 4)"),
    )
    INTEGER_PARAMETERS = ("kind", "road_class", "seed", "csv_axis")
    INPUTS = ()
    OUTPUTS = (
        Var("z_r", "m", "Road height under the tire"),
        Var("dz_r", "m/s", "Rate of the road height under the tire (d z_r / dt)"),
    )

    def __init__(self, profile_file="", **params):
        self.p = p = check_parameters(self.PARAMETERS, params)
        problems = []
        for name in self.INTEGER_PARAMETERS:
            if p[name] != int(p[name]):
                problems.append(f"{name} = {p[name]:g}: must be an integer")
        if problems:
            raise ParameterError("; ".join(problems))
        self.kind = int(p["kind"])
        self.profile_file = profile_file
        self.V = p["V"]
        if p["x_offset"] != 0.0 and self.V == 0.0 and self.kind in (SINE, CSV):
            raise ParameterError("x_offset = {:g} m with V = 0: a time shift needs V > 0"
                                 .format(p["x_offset"]))
        self._x0 = p["x_offset"]
        self._t0 = p["x_offset"] / self.V if p["x_offset"] != 0.0 else 0.0
        self._omega = 2.0 * math.pi * p["sine_frequency"]
        self._fade = p["fade_in"]
        self._csv_distance = p["csv_axis"] == 1.0
        self._at = (self._at_flat, self._at_iso, self._at_sine, self._at_bump,
                    self._at_csv)[self.kind]
        if self.kind == ISO8608:
            n_lo = 1.0 / p["wavelength_max"]
            n_hi = 1.0 / p["wavelength_min"]
            if not n_hi > n_lo:
                raise ParameterError(f"wavelength_min = {p['wavelength_min']:g} m: must be "
                                     f"< wavelength_max = {p['wavelength_max']:g} m")
            if n_hi * p["dx"] > 0.25:
                raise ParameterError(f"dx = {p['dx']:g} m: must be <= wavelength_min / 4 = "
                                     f"{p['wavelength_min'] / 4:g} m")
            n_points = 1 << max(4, math.ceil(math.log2(p["road_length"] / p["dx"])))
            self.period = n_points * p["dx"]
            self._n_points = n_points
            self._tab = unit_table(int(p["seed"]), n_points, p["dx"], n_lo, n_hi,
                                   p["waviness"])
            self._amp = math.sqrt(iso_gd0(int(p["road_class"])))
            self._inv_dx = 1.0 / p["dx"]
            self._amp_rate = self._amp * self.V / p["dx"]
        elif self.kind == CSV:
            if not profile_file:
                raise ParameterError("profile_file = '': kind 4 (CSV) needs a file")
            self._xs, self._zs = read_profile_csv(profile_file, p["csv_scale"],
                                                 "m" if self._csv_distance else "s")
        self.outputs = [0.0, 0.0]
        self.inputs = []
        self.reset()

    # --- state ------------------------------------------------------------------
    def reset(self):
        """Return to ``t = 0``."""
        self.t = 0.0
        self.evaluate()

    def get_state(self):
        """The state: the time (the profile is a pure function of it).

        Returns
        -------
        dict
            ``{"t": time [s]}``.
        """
        return {"t": self.t}

    def set_state(self, state):
        """Restore a state returned by :meth:`get_state`.

        Parameters
        ----------
        state : dict
            A value of :meth:`get_state`.
        """
        self.t = float(state["t"])
        self.evaluate()

    def check_inputs(self, t):
        """The road has no inputs: always ``None``.

        Parameters
        ----------
        t : float
            Time of the check [s] (unused).
        """
        return None

    # --- evaluation -------------------------------------------------------------
    def evaluate(self):
        """Set the outputs to the road at the unit's time."""
        o = self.outputs
        o[_Z_R], o[_DZ_R] = self._at(self.t)

    def step(self, t, h):
        """Advance to ``t + h``; ``None`` (the profile cannot fail).

        Parameters
        ----------
        t : float
            Time at the start of the step [s].
        h : float
            Step size [s].
        """
        self.t = t = t + h
        o = self.outputs
        o[_Z_R], o[_DZ_R] = self._at(t)
        return None

    def at(self, t):
        """Road height [m] and rate [m/s] at time ``t`` [s].

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        tuple of float
            ``(z_r, dz_r)``: height [m] and its rate [m/s].

        Examples
        --------
        >>> z, dz = RoadProfile(kind=KINDS["sine"], sine_amplitude=0.01).at(0.25)
        >>> round(z, 15), round(dz, 15)
        (0.01, 0.0)
        """
        return self._at(t)

    def _at_flat(self, t):
        return 0.0, 0.0

    def _at_iso(self, t):
        s = self.V * t + self._x0
        u = s * self._inv_dx
        j = math.floor(u)
        frac = u - j
        j %= self._n_points
        tab = self._tab
        z0 = tab[j]
        dz = tab[j + 1] - z0
        z = self._amp * (z0 + frac * dz)
        rate = self._amp_rate * dz  # amp * V / dx * (z_{j+1} - z_j)
        fade = self._fade
        if fade > 0.0 and s < fade:
            if s <= 0.0:
                return 0.0, 0.0
            arg = math.pi * s / fade
            ramp = 0.5 * (1.0 - math.cos(arg))
            dramp = 0.5 * math.pi / fade * math.sin(arg) * self.V
            return ramp * z, ramp * rate + dramp * z
        return z, rate

    def _at_sine(self, t):
        ts = t + self._t0
        om = self._omega
        A = self.p["sine_amplitude"]
        return A * math.sin(om * ts), A * om * math.cos(om * ts)

    def _at_bump(self, t):
        p = self.p
        V = self.V
        u = V * t + self._x0 - p["bump_position"]
        Lb = p["bump_length"]
        if u <= 0.0 or u >= Lb:
            return 0.0, 0.0
        arg = 2.0 * math.pi * u / Lb
        H = p["bump_height"]
        return 0.5 * H * (1.0 - math.cos(arg)), V * H * math.pi / Lb * math.sin(arg)

    def _at_csv(self, t):
        if self._csv_distance:
            a = self.V * t + self._x0
            rate = self.V
        else:
            a = t + self._t0
            rate = 1.0
        xs = self._xs
        zs = self._zs
        if a <= xs[0]:
            return zs[0], 0.0
        if a >= xs[-1]:
            return zs[-1], 0.0
        j = bisect.bisect_right(xs, a) - 1
        slope = (zs[j + 1] - zs[j]) / (xs[j + 1] - xs[j])
        return zs[j] + slope * (a - xs[j]), rate * slope


_Z_R, _DZ_R = int(RoadProfile.OUT.z_r), int(RoadProfile.OUT.dz_r)
