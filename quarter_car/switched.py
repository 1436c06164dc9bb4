"""Exact propagation of a linear vehicle whose tires may lift off (standard library only).

Symbols
-------
q : generalised displacements from static equilibrium (``nq``), ``dq`` their rates
r : road height under each tire (``nw``), extrapolated inside a step as ``r + dz_r tau``
F : absorber forces (``na``); positive ``F`` pushes the two ends of its
    deflection vector ``S`` together (down on the body, up on the wheel)
W : static load of a tire [N]; k_t, c_t : tire stiffness [N/m], damping [N s/m]
g : "would-be" total tire force ``W + k_t (r - z_u) + c_t (dz_r - dz_u)``

Model
-----
The vehicle is ``M ddq = -K q - C dq - sum_a S_a F_a + sum_w e_w T_w`` with
``K = sum k S S^T``, ``C = sum c S S^T`` and the dynamic tire force
``T_w = max(-W, k_t (r - z_u) + c_t (dz_r - dz_u))``: the total tire force
``W + T_w`` never pulls. The right-hand side is continuous and piecewise
linear; in each *mode* (the set of tires in contact) the augmented system

    d/dt [y; u] = [[A_m, B_m], [0, 0]] [y; u],   y = [q, dq, r],  u = [F, dz_r, 1]

is linear with constant coefficients: inputs are held over a step
(zero-order hold for ``F`` and ``dz_r``, hence a linear road ``r``), the last
input ``1`` carries gravity of a tire in the air. One step is then exactly
``y1 = Phi(h) [y0; u]`` with ``Phi = expm(M h)``, cached per mode and step
once a communication step repeats (a step size seen for the first time is
propagated by the Taylor flow below instead, to the same accuracy, so that
a variable-step master never pays for ``expm``).

Lift-off and touch-down are events of ``g`` changing sign. A step whose end
state contradicts its mode is redone: the crossing time is located by
regula falsi (Illinois) on ``g`` with the exact flow (Taylor series of the
matrix exponential applied to the state, steps of norm <= 1/2), the mode is
switched there and the rest of the step is propagated. Because the right-hand
side is continuous at ``g = 0``, a crossing time wrong by ``d`` perturbs the
velocities by only ``O(dg/dt d^2 / m_u)``. Steps longer than ``h_max`` are
split so that no crossing pair is missed within a step of a realistic road.

The C vehicle (``c_quarter_car/quarter_car.c``) implements these algorithms
with the same operation order (it always uses ``expm``, which is cheap in C);
the two agree to rounding.
"""

import math

# Taylor degree of the scaled exponential (||A|| <= 1/2: remainder < 1e-20).
EXPM_DEGREE = 16
# Illinois iterations and tolerances of the event location.
EVENT_MAX_ITER = 60
EVENT_TTOL = 1e-7  # relative to the substep: 0.1 ns at 1 ms
EVENT_GTOL = 1e-9  # relative to the static load of the tire
MAX_SWITCHES = 8  # per substep; beyond it the step is accepted (grazing contact)
# Work bounds of one communication step: a step refused beyond them says why, instead of
# running for hours (h = 1e9 s, h_max = 1e-12 s) or for ever (a mass of 1e-300 kg).
MAX_SUBSTEPS = 100_000  # substeps of h_max per step (about 1-2 s of Python work)
MAX_PIECES = 10_000  # Taylor pieces of one exact flow over a substep


class WorkLimitError(ValueError):
    """A step (or a parameter set) that would exceed the work bounds of one step."""


def mat_mul(A, B):
    """Product of two dense matrices given as lists of rows.

    Parameters
    ----------
    A : list of list of float
        Left factor, row by row [any unit].
    B : list of list of float
        Right factor, row by row [any unit].

    Returns
    -------
    list of list of float
        ``A B`` [product of the units].

    Examples
    --------
    >>> mat_mul([[1.0, 2.0], [3.0, 4.0]], [[0.0, 1.0], [1.0, 0.0]])
    [[2.0, 1.0], [4.0, 3.0]]
    """
    n = len(B[0])
    m = len(B)
    out = []
    for row in A:
        acc = [0.0] * n
        for k in range(m):
            a = row[k]
            if a != 0.0:
                Bk = B[k]
                for j in range(n):
                    acc[j] += a * Bk[j]
        out.append(acc)
    return out


def expm(M):
    """Matrix exponential by scaling and squaring of a Taylor polynomial.

    Parameters
    ----------
    M : list of lists
        Square matrix.

    Returns
    -------
    list of lists
        ``exp(M)``.

    Notes
    -----
    ``M`` is scaled by ``2^-s`` until its infinity norm is at most 1/2; the
    Taylor polynomial of degree :data:`EXPM_DEGREE` is evaluated by Horner's
    rule and squared ``s`` times.

    Examples
    --------
    >>> E = expm([[0.0, 1.0], [-1.0, 0.0]])
    >>> round(E[0][0] - math.cos(1.0), 14), round(E[0][1] - math.sin(1.0), 14)
    (0.0, 0.0)
    """
    n = len(M)
    norm = 0.0
    for row in M:
        srow = 0.0
        for x in row:
            srow += abs(x)
        if srow > norm:
            norm = srow
    s = 0
    while norm > 0.5:
        norm *= 0.5
        s += 1
    scale = math.ldexp(1.0, -s)
    A = [[x * scale for x in row] for row in M]
    E = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    for k in range(EXPM_DEGREE, 0, -1):
        AE = mat_mul(A, E)
        inv = 1.0 / k
        E = [[(1.0 if i == j else 0.0) + AE[i][j] * inv for j in range(n)] for i in range(n)]
    for _ in range(s):
        E = mat_mul(E, E)
    return E


def taylor_degree(x):
    """Smallest degree ``K`` with ``x^(K+1) / (K+1)! < 1e-18`` (``x <= 1/2``).

    Parameters
    ----------
    x : float
        Norm bound of the scaled matrix [-].

    Returns
    -------
    int
        The degree ``K``.
    """
    K = 1
    term = x * x / 2.0
    while term >= 1e-18 and K < EXPM_DEGREE:
        K += 1
        term *= x / (K + 1)
    return K


class ContactSystem:
    """Linear multibody vehicle with unilateral tires, propagated exactly.

    Parameters
    ----------
    masses : sequence of float
        Diagonal mass matrix (masses [kg] and inertias [kg m^2]), one per
        generalised coordinate.
    springs : sequence of (float, sequence of float)
        ``(k, S)``: a spring of stiffness ``k`` on the deflection ``S . q``.
    dampers : sequence of (float, sequence of float)
        ``(c, S)``: a viscous damper on the deflection rate ``S . dq``.
    absorbers : sequence of sequence of float
        Deflection vector ``S`` of each absorber port.
    tires : sequence of (int, float, float, float)
        ``(i, k_t, c_t, W)``: tire on coordinate ``i`` (a wheel), stiffness,
        damping and static load.
    h_max : float
        Longest internal substep [s].

    Notes
    -----
    State vector ``y = [q, dq, r]`` (length ``2 nq + nw``), input vector
    ``u = [F, dz_r, 1]`` (length ``na + nw + 1``). See the module docstring.
    """

    def __init__(self, masses, springs, dampers, absorbers, tires, h_max):
        self.nq = nq = len(masses)
        self.nw = nw = len(tires)
        self.na = na = len(absorbers)
        self.ny = 2 * nq + nw
        self.nu = na + nw + 1
        self.naug = self.ny + self.nu
        self.h_max = h_max
        self.masses = [float(m) for m in masses]
        self.tires = [(int(i), float(k), float(c), float(W)) for i, k, c, W in tires]
        # Force coefficient rows: force on coordinate i per unit of q_j / dq_j.
        self.K = [[0.0] * nq for _ in range(nq)]
        self.C = [[0.0] * nq for _ in range(nq)]
        for k, S in springs:
            for i in range(nq):
                for j in range(nq):
                    self.K[i][j] += k * S[i] * S[j]
        for c, S in dampers:
            for i in range(nq):
                for j in range(nq):
                    self.C[i][j] += c * S[i] * S[j]
        self.absorbers = [[float(s) for s in S] for S in absorbers]
        # Per tire: (mode bit, W, k_t, c_t, index of r, of z_u in y, of dz_r in u, of dz_u
        # in y), so that the hot path evaluates g without a method call per tire.
        self._gtab = tuple((1 << w, W, k, c, 2 * nq + w, i, na + w, nq + i)
                           for w, (i, k, c, W) in enumerate(self.tires))
        self._split = (None, 1, None)  # (h, substeps, substep) of the last substeps()
        self._rows = {}
        self._apply_a = {}
        self._rate = {}
        self._phi = {}
        self._h_last = None
        # The stiffest mode (every tire in contact) bounds the pieces of any flow over a
        # substep, which is never longer than h_max: refuse what cannot be stepped.
        pieces = self.flow_pieces((1 << nw) - 1, h_max)
        if not pieces <= MAX_PIECES:
            raise WorkLimitError(
                f"masses {self.masses} kg with h_max = {h_max:g} s: the fastest mode "
                f"({self._rate[(1 << nw) - 1]:.3g} 1/s) needs {pieces:.3g} Taylor pieces per "
                f"substep (at most {MAX_PIECES}); use realistic masses or a shorter h_max")

    # --- mode matrices ----------------------------------------------------------
    def rows(self, mode):
        """Rows of ``[A_m, B_m]`` (``ny`` rows of length ``naug``) for a contact bitmask.

        Parameters
        ----------
        mode : int
            Contact bitmask (bit ``w`` set: tire ``w`` in contact).

        Returns
        -------
        tuple of tuple of float
            The rows [1/s and SI input gains], cached per mode.
        """
        r = self._rows.get(mode)
        if r is not None:
            return r
        nq, nw, na, ny = self.nq, self.nw, self.na, self.ny
        rows = []
        for i in range(nq):  # d q_i / dt = dq_i
            row = [0.0] * self.naug
            row[nq + i] = 1.0
            rows.append(row)
        for i in range(nq):  # d dq_i / dt = force_i / m_i
            f = [0.0] * self.naug
            for j in range(nq):
                f[j] = -self.K[i][j]
                f[nq + j] = -self.C[i][j]
            for a in range(na):
                f[ny + a] = -self.absorbers[a][i]
            for w, (iw, k_t, c_t, W) in enumerate(self.tires):
                if iw != i:
                    continue
                if mode >> w & 1:
                    f[i] = f[i] + (-k_t)
                    f[nq + i] = f[nq + i] + (-c_t)
                    f[2 * nq + w] = k_t
                    f[ny + na + w] = c_t
                else:
                    f[ny + na + nw] = -W
            inv_m = 1.0 / self.masses[i]
            rows.append([x * inv_m for x in f])
        for w in range(nw):  # d r_w / dt = dz_rw
            row = [0.0] * self.naug
            row[ny + na + w] = 1.0
            rows.append(row)
        rows = tuple(tuple(row) for row in rows)
        self._rows[mode] = rows
        self._apply_a[mode] = compile_rows(rows)
        # Bound of the eigenvalues: sqrt(stiffness / mass) + damping / mass.
        kmax = 0.0
        cmax = 0.0
        for i in range(nq):
            row = rows[nq + i]
            ks = 0.0
            for j in range(nq):
                ks += abs(row[j])
            for w in range(nw):
                ks += abs(row[2 * nq + w])
            cs = 0.0
            for j in range(nq):
                cs += abs(row[nq + j])
            if ks > kmax:
                kmax = ks
            if cs > cmax:
                cmax = cs
        self._rate[mode] = math.sqrt(kmax) + cmax
        return rows

    def phi(self, mode, h):
        """Top ``ny`` rows of ``expm([[A_m, B_m], [0, 0]] h)`` and their straight-line function.

        Parameters
        ----------
        mode : int
            Contact bitmask.
        h : float
            Step [s].

        Returns
        -------
        rows : tuple of tuple of float
            ``Phi`` (``ny`` rows of length ``naug``) [-, s and SI input gains].
        apply : callable
            ``apply(*y, *u)`` returns the tuple ``Phi [y; u]``.

        Notes
        -----
        Cached per ``(mode, h)``. ``apply`` is compiled from the coefficients
        (zeros left out, the sum taken left to right), so that a step costs
        one call of a function of constants instead of indexing into lists.
        """
        key = (mode, h)
        P = self._phi.get(key)
        if P is not None:
            return P
        rows = self.rows(mode)
        n = self.naug
        M = [[x * h for x in row] for row in rows] + [[0.0] * n for _ in range(self.nu)]
        E = expm(M)
        rows = tuple(tuple(E[i]) for i in range(self.ny))
        P = (rows, compile_rows(rows))
        if len(self._phi) > 64:  # a master that changes h every step
            self._phi.clear()
        self._phi[key] = P
        return P

    # --- contact functions ------------------------------------------------------
    def g(self, w, y, u):
        """Would-be total force [N] of tire ``w`` (``>= 0`` means contact).

        Parameters
        ----------
        w : int
            Tire index.
        y : sequence of float
            State ``y = [q, dq, r]`` [m, m/s, m].
        u : sequence of float
            Held inputs ``u = [F, dz_r, 1]`` [N, m/s, -].

        Returns
        -------
        float
            ``g_w`` [N].
        """
        i, k_t, c_t, W = self.tires[w]
        nq = self.nq
        return W + k_t * (y[2 * nq + w] - y[i]) + c_t * (u[self.na + w] - y[nq + i])

    def mode_of(self, y, u):
        """Contact bitmask of the state: bit ``w`` set when ``g_w >= 0``.

        Parameters
        ----------
        y : sequence of float
            State ``y = [q, dq, r]`` [m, m/s, m].
        u : sequence of float
            Held inputs ``u = [F, dz_r, 1]`` [N, m/s, -].

        Returns
        -------
        int
            The bitmask.
        """
        mode = 0
        for w in range(self.nw):
            if self.g(w, y, u) >= 0.0:
                mode |= 1 << w
        return mode

    def _wrong(self, w, gval, mode):
        """True when ``gval`` contradicts the mode of tire ``w``."""
        if mode >> w & 1:
            return gval < 0.0
        return gval > 0.0

    # --- propagation ------------------------------------------------------------
    def flow(self, mode, y, u, tau):
        """Exact flow of mode ``mode`` over ``tau`` from ``y`` (Taylor on the vector).

        The interval is split into ``p`` pieces with ``rate * tau / p <= 1/2``;
        each piece applies the Taylor polynomial of ``exp(A tau/p)`` by
        Horner's rule, with the degree from :func:`taylor_degree`.

        Parameters
        ----------
        mode : int
            Contact bitmask.
        y : sequence of float
            State ``y = [q, dq, r]`` [m, m/s, m].
        u : sequence of float
            Held inputs ``u = [F, dz_r, 1]`` [N, m/s, -].
        tau : float
            Duration [s].

        Returns
        -------
        list of float
            State after ``tau`` [m, m/s, m].

        Raises
        ------
        WorkLimitError
            When more than ``MAX_PIECES`` pieces would be needed.
        """
        p = self.flow_pieces(mode, tau)  # builds the mode's rows
        A = self._apply_a[mode]
        x = self._rate[mode] * tau
        if not p <= MAX_PIECES:
            raise WorkLimitError(f"an exact flow over {tau:g} s needs {p:.3g} Taylor pieces "
                                 f"(at most {MAX_PIECES})")
        p = int(p)
        hp = tau / p
        K = taylor_degree(x / p)
        u = tuple(u)
        y = list(y)
        for _ in range(p):
            w = y
            for k in range(K, 0, -1):
                c = hp / k
                w = [a + c * b for a, b in zip(y, A(*w, *u))]
            y = w
        return y

    def flow_pieces(self, mode, tau):
        """Pieces :meth:`flow` splits ``tau`` into: fewest ``p >= 1`` with ``rate tau / p <= 1/2``.

        A float (``inf`` for a non-finite rate), so that a huge count is not built as an int.

        Parameters
        ----------
        mode : int
            Contact bitmask.
        tau : float
            Duration [s].

        Returns
        -------
        float
            The number of pieces [-].
        """
        self.rows(mode)
        x = self._rate[mode] * tau
        if not math.isfinite(x):
            return math.inf
        return float(max(1, math.ceil(2.0 * x)))

    def advance(self, y, u, h):
        """State after ``h`` with inputs ``u`` held; ``y`` is not modified.

        Parameters
        ----------
        y : sequence of float
            State ``y = [q, dq, r]`` [m, m/s, m].
        u : sequence of float
            Held inputs ``u = [F, dz_r, 1]`` [N, m/s, -].
        h : float
            Step [s].

        Returns
        -------
        list of float
            New state ``y`` [m, m/s, m].
        int
            Number of mode switches located in the step.
        """
        h = float(h)
        n, hs = self.substeps(h)
        cache = h == self._h_last  # the communication step repeats: worth an expm
        self._h_last = h
        switches = 0
        for _ in range(n):
            y, s = self._substep(y, u, hs, cache)
            switches += s
        return y, switches

    def substeps(self, h):
        """Number and length ``(n, hs)`` of the substeps :meth:`advance` splits ``h`` into.

        ``n = 1`` up to :attr:`h_max`, else the fewest substeps no longer than it.

        Parameters
        ----------
        h : float
            Communication step [s].

        Returns
        -------
        n : int
            Number of substeps.
        hs : float
            Their length [s].

        Raises
        ------
        WorkLimitError
            When more than ``MAX_SUBSTEPS`` would be needed.
        """
        h = float(h)
        if h != self._split[0]:
            n = 1
            if h > self.h_max:
                nf = math.ceil(h / self.h_max * (1.0 - 1e-12)) if math.isfinite(h) else math.inf
                if not nf <= MAX_SUBSTEPS:
                    raise WorkLimitError(
                        f"step h = {h:g} s needs {float(nf):.3g} substeps of h_max = "
                        f"{self.h_max:g} s (at most {MAX_SUBSTEPS} per step): use a shorter "
                        "communication step or a longer h_max")
                n = int(nf)
            self._split = (h, n, h / n)
        return self._split[1], self._split[2]

    def trial(self, mode, y, u, h, cache=True):
        """State after ``h`` in mode ``mode`` without switching (list).

        With ``cache`` the propagator of ``(mode, h)`` is computed once and
        reused; without it a propagator not yet cached is replaced by
        :meth:`flow`, so that a master changing the step every time never
        pays for ``expm``.

        Parameters
        ----------
        mode : int
            Contact bitmask.
        y : sequence of float
            State ``y = [q, dq, r]`` [m, m/s, m].
        u : sequence of float
            Held inputs ``u = [F, dz_r, 1]`` [N, m/s, -].
        h : float
            Step [s].
        cache : bool
            Whether to compute and keep the propagator of ``(mode, h)``.

        Returns
        -------
        list of float
            The trial state [m, m/s, m].
        """
        P = self._phi.get((mode, h))
        if P is None:
            if not cache:
                return self.flow(mode, y, u, h)
            P = self.phi(mode, h)
        return list(P[1](*y, *u))

    def _substep(self, y, u, h, cache):
        # mode_of, trial and the _wrong test of every tire, inlined (the common case: no
        # tire changes its contact within the substep).
        gtab = self._gtab
        mode = 0
        for bit, W, k_t, c_t, ir, iz, iu, iv in gtab:
            if W + k_t * (y[ir] - y[iz]) + c_t * (u[iu] - y[iv]) >= 0.0:
                mode |= bit
        P = self._phi.get((mode, h))
        if P is not None:
            y1 = list(P[1](*y, *u))
        else:
            y1 = self.trial(mode, y, u, h, cache)
        for bit, W, k_t, c_t, ir, iz, iu, iv in gtab:
            g1 = W + k_t * (y1[ir] - y1[iz]) + c_t * (u[iu] - y1[iv])
            if (g1 < 0.0) if mode & bit else (g1 > 0.0):
                return self.switch_within(mode, y, y1, u, h)
        return y1, 0

    def switch_within(self, mode, y, y1, u, h):
        """State after ``h`` from ``y`` when the trial ``y1`` of ``mode`` contradicts it.

        Locates the first crossing, switches the mode there and propagates the
        rest of the substep (repeatedly, up to :data:`MAX_SWITCHES`).

        Parameters
        ----------
        mode : int
            Contact bitmask at the start.
        y : sequence of float
            State ``y = [q, dq, r]`` [m, m/s, m].
        y1 : sequence of float
            The trial state after ``h`` in ``mode`` [m, m/s, m].
        u : sequence of float
            Held inputs ``u = [F, dz_r, 1]`` [N, m/s, -].
        h : float
            Substep [s].

        Returns
        -------
        list of float, int
            State after ``h`` [m, m/s, m] and the number of switches.
        """
        y0 = list(y)
        remaining = h
        switches = 0
        while True:
            tau, w = self._first_crossing(mode, y0, y1, u, remaining)
            y0 = self.flow(mode, y0, u, tau) if tau > 0.0 else y0
            remaining -= tau
            mode ^= 1 << w
            switches += 1
            y1 = self.flow(mode, y0, u, remaining) if remaining > 0.0 else list(y0)
            if remaining <= 0.0 or switches >= MAX_SWITCHES:
                return y1, switches
            if not any(self._wrong(w, self.g(w, y1, u), mode) for w in range(self.nw)):
                return y1, switches

    def _first_crossing(self, mode, y0, y1, u, span):
        """Earliest ``(tau, tire)`` at which a tire's ``g`` crosses zero in ``[0, span]``."""
        best_tau = span
        best_w = -1
        for w in range(self.nw):
            gb = self.g(w, y1, u)
            if not self._wrong(w, gb, mode):
                continue
            ga = self.g(w, y0, u)
            if self._wrong(w, ga, mode) or ga == 0.0:
                tau = 0.0  # grazing: switch at once
            else:
                tau = self._locate(mode, w, y0, u, span, ga, gb)
            if best_w < 0 or tau < best_tau:
                best_tau = tau
                best_w = w
        return best_tau, best_w

    def _locate(self, mode, w, y0, u, span, ga, gb):
        """Illinois regula falsi for ``g_w(tau) = 0`` on ``[0, span]``."""
        a = 0.0
        b = span
        ttol = EVENT_TTOL * span
        gtol = EVENT_GTOL * self.tires[w][3]
        side = 0
        c = b
        for _ in range(EVENT_MAX_ITER):
            c = b - gb * (b - a) / (gb - ga)
            if not (a < c < b):
                c = 0.5 * (a + b)
            gc = self.g(w, self.flow(mode, y0, u, c), u)
            if abs(gc) <= gtol:
                break
            if self._wrong(w, gc, mode):
                b = c
                gb = gc
                if side == -1:
                    ga *= 0.5
                side = -1
            else:
                a = c
                ga = gc
                if side == 1:
                    gb *= 0.5
                side = 1
            if b - a <= ttol:
                c = a
                break
        return c


def compile_rows(rows):
    """Function ``f(a0, a1, ...)`` returning ``tuple(sum_j row[j] a_j for row in rows)``.

    Terms with a zero coefficient are left out (adding an exact zero changes
    nothing); each sum is taken left to right, like the loops of the C twin.

    Parameters
    ----------
    rows : sequence of sequence of float
        The coefficients, one row per result [any unit].

    Returns
    -------
    callable
        ``f(*a)`` returning one float per row.

    Examples
    --------
    >>> compile_rows(((1.0, 0.0, 2.0), (0.0, 0.0, 0.0)))(1.0, 5.0, 3.0)
    (7.0, 0.0)
    """
    nargs = len(rows[0])
    args = ", ".join(f"a{j}" for j in range(nargs))
    exprs = []
    for row in rows:
        terms = [f"{float(c)!r} * a{j}" for j, c in enumerate(row) if c != 0.0]
        exprs.append(" + ".join(terms) if terms else "0.0")
    src = f"def f({args}):\n    return ({', '.join(exprs)},)\n"
    namespace = {}
    exec(compile(src, "<propagator>", "exec"), namespace)  # noqa: S102 - generated from floats
    return namespace["f"]
