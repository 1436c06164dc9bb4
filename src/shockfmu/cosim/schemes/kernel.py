"""The C kernel of the fixed explicit step: batches of steps without a Python call per FMI call.

A fixed-step run at order 0 without algebraic loops and without rollback
spends most of the master's own time in the calls themselves: a ctypes
call costs about 1 us (1.7 us for ``fmi2DoStep``, which converts two
floats), eight of them per step on the quarter car, plus the loop that
compares and copies the inputs.  ``explicit_kernel.c`` makes the same
calls with the same values from C, for a batch of steps, and copies the
buffer after each step into the master's chunk of recorded rows (see its
header for the step it takes; :meth:`ExplicitStepper.step
<shockfmu.cosim.schemes.explicit.ExplicitStepper.step>` is the same step in
Python, and ``tests/cosim/test_master_schemes.py`` compares the two).

The kernel is compiled on first use with the system's C compiler into the
user's cache folder (``$XDG_CACHE_HOME/shockfmu/kernel``, default
``~/.cache/shockfmu/kernel``; the temp folder if that cannot be written),
under a name that hashes source, compiler and flags; without a compiler, or
where the build fails, :func:`library` returns None and the master takes the
Python step.

The ctypes structures here mirror ``link_t``, ``unit_t`` and ``plan_t`` of
the C source field for field.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["KernelSteps", "library"]

SOURCE = Path(__file__).with_name("explicit_kernel.c")
CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-Wall", "-Wextra", "-shared", "-fPIC",
          "-fvisibility=hidden")
"""``-ffp-contract=off``: no fused multiply-add, so ``factor * y + offset`` rounds as in Python."""
CALLS = {1: "fmi2SetReal", 2: "fmi2DoStep", 3: "fmi2GetReal"}
"""The ``fail_call`` codes of the C source."""

_c_long, _c_double, _p = ctypes.c_long, ctypes.c_double, ctypes.c_void_p


class _Link(ctypes.Structure):
    _fields_ = [("i", _c_long), ("J", _c_long), ("factor", _c_double), ("offset", _c_double)]


class _Unit(ctypes.Structure):
    _fields_ = [("component", _p), ("set_real", _p), ("get_real", _p), ("do_step", _p),
                ("in_vr", _p), ("n_in", ctypes.c_size_t), ("inp", _p),
                ("out_vr", _p), ("n_out", ctypes.c_size_t), ("out", _p),
                ("links", _p), ("n_links", _c_long), ("ft_links", _p), ("n_ft_links", _c_long),
                ("held", _c_long)]


class _Plan(ctypes.Structure):
    _fields_ = [("n_units", _c_long), ("units", _p), ("n_ft", _c_long), ("ft_order", _p),
                ("jacobi", _c_long), ("big", _p), ("n_big", _c_long), ("held_width", _c_long),
                ("fail_unit", _c_long), ("fail_call", _c_long), ("fail_status", _c_long),
                ("fail_time", _c_double)]


_LIBRARY = []  # [function or None] once looked for


def library():
    """The kernel's entry point ``shockfmu_explicit_steps``, compiled on first use.

    Returns
    -------
    ctypes function pointer or None
        None without a C compiler or when the build fails (the master then
        steps in Python).
    """
    if not _LIBRARY:
        _LIBRARY.append(_load())
    return _LIBRARY[0]


def _load():
    from shockfmu.fmu.hosts import compile_cached, find_c_compiler

    compiler = find_c_compiler() if os.name == "posix" else None
    if compiler is None:
        return None
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    for build_dir in _cache_dirs():
        try:
            path = compile_cached(compiler, CFLAGS, SOURCE, (), build_dir, "explicit_kernel",
                                  suffix)
            fn = ctypes.CDLL(str(path)).shockfmu_explicit_steps
            break
        except (subprocess.CalledProcessError, OSError, AttributeError):
            continue
    else:
        return None
    fn.restype = _c_long
    fn.argtypes = [ctypes.POINTER(_Plan), _c_double, _c_double, _c_long, _c_long, _p, _p, _p, _p]
    return fn


def _cache_dirs():
    """Where the compiled kernel is kept: the user's cache folder, else the temp folder."""
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    yield Path(cache) / "shockfmu" / "kernel"
    yield Path(tempfile.gettempdir()) / f"shockfmu-kernel-{os.getuid()}"


def _address(obj):
    return ctypes.cast(obj, _p).value


def _links(conns):
    arr = (_Link * max(len(conns), 1))()
    for k, c in enumerate(conns):
        arr[k] = _Link(c.i, c.J, c.factor, c.offset)
    return arr


class KernelSteps:
    """A plan's units as the kernel's tables, and batches of steps through it.

    Parameters
    ----------
    plan : shockfmu.cosim.plan.Plan
        The compiled plan (order 0 steps, no loops, never rolled back).
    jacobi : bool
        Jacobi (every input from ``t_k``) instead of Gauss-Seidel.
    ft_order : list of shockfmu.cosim.plan.Unit
        The feed-through pass (:meth:`~shockfmu.cosim.plan.Plan.feedthrough_order`).
    function : ctypes function pointer
        From :func:`library`.
    capacity : int
        The most steps of one batch.
    """

    def __init__(self, plan, jacobi, ft_order, function, capacity):
        if plan.noset != 1:
            raise RuntimeError("the kernel is for runs that never roll back")
        self.function = function
        self.capacity = int(capacity)
        units = plan.units
        pos = {u.name: k for k, u in enumerate(units)}
        self._keep = []  # ctypes objects the tables point into
        table = (_Unit * max(len(units), 1))()
        width = 0
        self.held_of = {}  # unit name -> its columns: first input, first output, end
        for k, u in enumerate(units):
            links, ft = _links(u.conns), _links(u.ft_conns)
            self._keep += [links, ft]
            held = -1
            if u.keep:
                held = width
                width += u.n_in + u.n_out
                self.held_of[u.name] = (held, held + u.n_in, width)
            table[k] = _Unit(
                u.c.value, _address(u.set_real), _address(u.get_real), _address(u.do_step),
                ctypes.addressof(u.in_vr), u.n_in, ctypes.addressof(u.inp),
                ctypes.addressof(u.out_vr), u.n_out, ctypes.addressof(u.out),
                ctypes.addressof(links), len(u.conns), ctypes.addressof(ft), len(u.ft_conns),
                held)
        order = (_c_long * max(len(ft_order), 1))(*[pos[u.name] for u in ft_order])
        self._keep += [table, order]
        self._units = units
        self.width = width
        self.held = np.zeros((self.capacity, max(width, 1)))
        self._plan = _Plan(len(units), ctypes.addressof(table), len(ft_order),
                           ctypes.addressof(order), int(bool(jacobi)), ctypes.addressof(plan.big),
                           len(plan.names), width, -1, 0, 0, 0.0)
        self._plan_ref = ctypes.byref(self._plan)

    def run(self, t0, h, k0, rows, times, stop):
        """Steps ``k0, k0 + 1, ...`` of ``t_k = t0 + k h``, one per row of ``rows``.

        Parameters
        ----------
        t0 : float
            Start time of the run [s].
        h : float
            Step size [s].
        k0 : int
            Index of the first step.
        rows : numpy.ndarray
            C-contiguous ``(n, len(plan.names))`` block that receives the buffer
            after each step (``n <= capacity``) [output units].
        times : numpy.ndarray
            ``(n,)`` block that receives the end time of each step [s].
        stop : ctypes array of c_int
            The run stops before a step when ``stop[0]`` is set.

        Returns
        -------
        int
            The steps done: ``n``, fewer on a stop request or a failed call
            (then :meth:`raise_failure` raises).
        """
        n = len(times)
        if n > self.capacity or not rows.flags.c_contiguous or rows.shape[0] != n:
            raise ValueError(f"a batch of {n} steps into rows {rows.shape}: at most "
                             f"{self.capacity} contiguous rows")
        return self.function(self._plan_ref, t0, h, k0, n, rows.ctypes.data,
                             times.ctypes.data, self.held.ctypes.data if self.width else None,
                             ctypes.addressof(stop))

    def held_values(self, n):
        """Per unit the ledger reads, what the last batch's ``n`` steps held.

        Parameters
        ----------
        n : int
            Steps of the last batch.

        Returns
        -------
        dict
            Unit name -> ``(inputs, outputs)``, arrays ``(n, n_in)`` of the
            inputs held over each step and ``(n, n_out)`` of the outputs
            right after it [declared units].
        """
        return {name: (self.held[:n, i0:o0], self.held[:n, o0:end])
                for name, (i0, o0, end) in self.held_of.items()}

    def raise_failure(self):
        """Raise the unit's :class:`~shockfmu.cosim.fmi.FMIStatusError` if a call failed."""
        p = self._plan
        if p.fail_call:
            u = self._units[p.fail_unit]
            raise u.inst.fail(CALLS[p.fail_call], p.fail_status, p.fail_time)
