"""The co-simulation master: options, run and results over a compiled plan.

:class:`Master` checks its options, builds the dependency graph
(:mod:`shockfmu.cosim.graph`), compiles the plan of FMI calls
(:mod:`shockfmu.cosim.plan`), steps it with one coupling scheme and
assembles the :class:`~shockfmu.cosim.results.Result`:

* :mod:`shockfmu.cosim.schemes.explicit` -- Gauss-Seidel and Jacobi with
  held (extrapolated) inputs, fixed steps;
* :mod:`shockfmu.cosim.schemes.implicit` -- every unit steps with its
  inputs' end-of-step values (Newton with rollback), fixed steps;
* :mod:`shockfmu.cosim.schemes.adaptive` -- Gauss-Seidel with a step chosen
  by a PI controller from step doubling or the energy residual, with
  rollback;
* :mod:`shockfmu.cosim.newton` -- the fixed-point and Newton iteration that
  algebraic loops and implicit coupling share.

Symbols
-------
t_k = t_0 + k h : communication points of a fixed-step run [s]
y : coupled outputs (connection starts);  u = factor y + offset : inputs
p : extrapolation order of the held inputs (0, 1, 2)

Hot path
--------
Value references, input arrays and output arrays are ctypes arrays built
once; the outputs of every unit are views into one buffer, so recording a
communication point is a single numpy copy.  An input is sent to its FMU only
when its value changed.  FMI calls go straight to the library's function
pointers.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import time as _time

import numpy as np

from shockfmu.cosim.fmi import FMUPool
from shockfmu.cosim.graph import DependencyGraph, read_interface
from shockfmu.cosim.plan import compile_plan
from shockfmu.cosim.schemes.adaptive import ERROR_ESTIMATES, SAFETY, AdaptiveStepper
from shockfmu.cosim.schemes.explicit import ExplicitStepper
from shockfmu.cosim.schemes.implicit import ImplicitStepper
from shockfmu.errors import CouplingError, ParameterError

__all__ = ["ALGORITHMS", "COUPLINGS", "ERROR_ESTIMATES", "Master"]

ALGORITHMS = ("gauss-seidel", "jacobi", "adaptive")
COUPLINGS = ("explicit", "implicit")

PROGRESS_EVERY = 256
"""Fixed steps between two updates of the progress bar."""


class Master:
    """Co-simulation master for a :class:`~shockfmu.ssp.model.System` of FMI 2.0 FMUs.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        Components (FMU paths and start values) and connections
        (``end = factor * start + offset``).
    algorithm : {"gauss-seidel", "jacobi", "adaptive"}
        Coupling scheme; ``"adaptive"`` is Gauss-Seidel with a variable step
        and rollback.
    step : float, optional
        Communication step [s] (initial step of ``"adaptive"``); default
        ``system.step_size``, else 1 ms.
    extrapolation : {0, 1, 2}
        Order of the polynomial that gives the held input values. A source that a
        straight line through its last two values predicted worse than holding it
        (:data:`~shockfmu.cosim.schemes.explicit.ROUGH`) is named in the result's
        ``loop_stats["extrapolation_rough"]`` and the master's messages.
    tol : float
        Relative tolerance of the adaptive error estimate (``"adaptive"``).
    min_step, max_step : float, optional
        Bounds of the adaptive step [s]; default ``step * 1e-4`` and
        ``step * 100``.
    error_estimate : {"doubling", "energy", "both"}
        What the adaptive controller measures.
    energy_atol : float
        Absolute floor of the energy-residual test [J].
    atol : float
        Absolute floor of the step-doubling test (in the outputs' units).
    safety : float
        Safety factor of the step-size controller.
    loop_tol : float
        Relative tolerance of algebraic-loop residuals.
    loop_max_iter : int
        Newton iterations allowed per loop solve (after at most
        :data:`~shockfmu.cosim.newton.FIXED_POINT_MAX_ITER` = 30 fixed-point
        iterations, fewer when Newton is expected to be cheaper).
    start_time : float, optional
        Default ``system.start_time``.
    consistent_outputs : bool
        Recompute feed-through outputs that are only recorded (not connected)
        at every communication point as well; ``False`` saves FMI calls.
    feedthrough : bool
        Honour the FMUs' declared direct feed-through (re-read an output after
        setting the inputs it depends on). ``False`` reads every output only
        right after its unit's step, which is what libcosim's fixed-step
        algorithm does: with ``"jacobi"`` the two then agree to rounding.
    coupling : {"explicit", "implicit"}
        ``"explicit"``: each unit steps once with held inputs (the scheme
        chosen by ``algorithm``). ``"implicit"``: every unit steps with its
        inputs' values at the end of the step, found by Newton iteration
        with rollback (needs ``canGetAndSetFMUstate``; about two evaluations
        of the system per step once the Jacobian is known). Use it for an
        absorber with reflected inertia that is always engaged, whose
        acceleration-dependent force an explicit step passes on one step late;
        behind a one-way clutch the explicit step is the more accurate (a step
        in which the clutch switches has no fixed point and is stepped
        explicitly, ``tests/cosim/test_implicit_switch.py``).
    pool : shockfmu.cosim.fmi.FMUPool, optional
        Extracts the FMUs and owns their instances (an object with the
        interface of :class:`~shockfmu.cosim.fmi.FMUPool`: ``instances``,
        ``instantiate(interface)``, ``close()``, ``shutdown_errors``); it is
        closed when :meth:`run` returns.  Default: a new
        ``FMUPool(keep=True)`` for every run, which extracts each FMU file
        once in the process and keeps its slave code imported for the next
        runs (the files are removed when the process exits).

    Attributes
    ----------
    graph : DependencyGraph or None
        Set by :meth:`run`.
    instances : dict
        Component name -> :class:`~shockfmu.cosim.fmi.FMUInstance` of the last
        run (all freed once :meth:`run` returns or raises).

    Examples
    --------
    A bench rig imposes ``x = A sin(2 pi f t)`` on a viscous absorber (5000 N s/m
    in both directions); the force it reports is ``c v``, with ``v`` the rig's
    velocity held over the step:

    >>> import math
    >>> from shockfmu.fmu.build import ensure_built
    >>> from shockfmu.ssp.model import Component, Connection, System
    >>> f = {k: str(p) for k, p in ensure_built(["bench_rig", "viscous"]).items()}
    >>> system = System("rig",
    ...     [Component("rig", f["bench_rig"], parameters={"amplitude": 0.01,
    ...                                                   "frequency": 2.0}),
    ...      Component("damper", f["viscous"])],
    ...     [Connection("rig", "x", "damper", "x"), Connection("rig", "v", "damper", "v")])
    >>> r = Master(system, "gauss-seidel", step=1e-3).run(0.25, progress=False)
    >>> r.accepted_steps
    250
    >>> v = 0.01 * 2 * math.pi * 2.0 * math.cos(2 * math.pi * 2.0 * 0.25)
    >>> bool(abs(r["damper.F"][-1] - 5000.0 * v) < 1e-6 * 5000.0 * 0.13)
    True
    """

    def __init__(self, system, algorithm="gauss-seidel", step=None, extrapolation=0, tol=1e-3,
                 *, min_step=None, max_step=None, error_estimate="doubling", energy_atol=1e-6,
                 atol=1e-9, safety=SAFETY, loop_tol=1e-9, loop_max_iter=30, start_time=None,
                 consistent_outputs=True, feedthrough=True, coupling="explicit", pool=None):
        problems = []
        if algorithm not in ALGORITHMS:
            problems.append(f"algorithm = {algorithm!r}: must be one of {', '.join(ALGORITHMS)}")
        if step is None:
            step = system.step_size if system.step_size else 1e-3
        if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
            problems.append(f"step = {step!r} s: must be a finite number > 0")
        if extrapolation not in (0, 1, 2):
            problems.append(f"extrapolation = {extrapolation!r}: must be 0, 1 or 2")
        if not (isinstance(tol, (int, float)) and tol > 0):
            problems.append(f"tol = {tol!r}: must be > 0")
        if error_estimate not in ERROR_ESTIMATES:
            problems.append(f"error_estimate = {error_estimate!r}: must be one of "
                            f"{', '.join(ERROR_ESTIMATES)}")
        if not 0 < safety <= 1:
            problems.append(f"safety = {safety!r}: must be in (0, 1]")
        if coupling not in COUPLINGS:
            problems.append(f"coupling = {coupling!r}: must be one of {', '.join(COUPLINGS)}")
        elif coupling == "implicit" and algorithm == "adaptive":
            problems.append("coupling = 'implicit' runs fixed steps; algorithm 'adaptive' "
                            "cannot be combined with it")
        elif coupling == "implicit" and extrapolation:
            problems.append(f"extrapolation = {extrapolation!r}: the implicit step holds the "
                            "inputs' values at the end of the step; use extrapolation 0")
        if problems:
            raise ParameterError("; ".join(problems))
        self.coupling = coupling
        self.system = system
        self.algorithm = algorithm
        self.step = float(step)
        self.extrapolation = int(extrapolation)
        self.tol = float(tol)
        self.min_step = float(min_step) if min_step is not None else self.step * 1e-4
        self.max_step = float(max_step) if max_step is not None else self.step * 100.0
        if not 0 < self.min_step <= self.step <= self.max_step:
            raise ParameterError(f"min_step = {self.min_step:g} s <= step = {self.step:g} s <= "
                                 f"max_step = {self.max_step:g} s does not hold")
        self.error_estimate = error_estimate
        self.energy_atol = float(energy_atol)
        self.atol = float(atol)
        self.safety = float(safety)
        self.loop_tol = float(loop_tol)
        self.loop_max_iter = int(loop_max_iter)
        self.start_time = start_time
        self.consistent_outputs = consistent_outputs
        self.feedthrough = bool(feedthrough)
        self.pool = pool
        self.graph = None
        self.instances = {}
        # Set by request_stop; a C int, which the kernel's batches read before each step.
        self._stop = (ctypes.c_int * 1)()

    def request_stop(self):
        """Ask the current (or next) :meth:`run` to stop at the end of its current step.

        Safe to call from a signal handler: it only sets a flag, which the run
        reads before each step.  The run then returns a :class:`Result` of the
        steps done, marked partial; the flag is cleared when :meth:`run` returns.
        """
        self._stop[0] = 1

    def run(self, stop_time=None, progress=True, recorder=None):
        """Run the system from the start time to ``stop_time``.

        Parameters
        ----------
        stop_time : float, optional
            End time [s]; default ``system.stop_time``.
        progress : bool
            Show a progress bar on stderr when the run takes more than a few
            seconds.
        recorder : shockfmu.cosim.results.Recorder, optional
            Receives the communication points in chunks while the run goes on
            (to stream them to a file and summarise them without keeping
            them); default: a recorder that keeps them all, so the result has
            the arrays.

        Returns
        -------
        shockfmu.cosim.results.Result

        Raises
        ------
        CouplingError
            When a unit fails (:class:`~shockfmu.cosim.fmi.FMIStatusError`
            names the unit, the FMI call, the time and the unit's log
            messages), an algebraic loop does not converge, or the adaptive
            step falls below ``min_step``.  Every FMU is terminated and freed
            before the error propagates.
        ParameterError
            For an inadmissible stop time.
        """
        from shockfmu.cosim.results import ProgressBar, Recorder, Result, _uniform_step

        system = self.system
        t0 = float(self.start_time if self.start_time is not None else system.start_time or 0.0)
        t_end = stop_time if stop_time is not None else system.stop_time
        if t_end is None or not (math.isfinite(t_end) and t_end > t0):
            raise ParameterError(f"stop_time = {t_end!r} s: must be a finite number > start "
                                 f"time {t0:g} s")
        t_end = float(t_end)
        self._t_end = t_end
        graph = self.graph = self._graph()
        self._check_capabilities(graph, t0, t_end)
        pool = self.pool if self.pool is not None else FMUPool(keep=True)
        self.instances = pool.instances
        rec = recorder if recorder is not None else Recorder(keep=True, envelope=0)
        self._rec = rec
        self._partial = None
        self.loop_stats = {}
        notes, counted = [], None  # the scheme's notes, and the stats key that counts them
        wall0 = _time.perf_counter()
        bar = ProgressBar(t0, t_end, enabled=progress)
        try:
            plan = self._plan = compile_plan(
                system, graph, pool, t0, t_end, algorithm=self.algorithm,
                consistent_outputs=self.consistent_outputs, loop_tol=self.loop_tol,
                loop_max_iter=self.loop_max_iter)
            self.ledger = plan.ledger
            self.loop_stats = plan.stats
            implicit = (ImplicitStepper(plan, self.algorithm) if self.coupling == "implicit"
                        else None)
            if implicit is not None:
                notes, counted = implicit.notes, "coupling_unconverged"
            for u in plan.units:
                u.inst.enter_initialization(t0)
            for u in plan.units:
                u.inst.exit_initialization(t0)
            plan.initialize(t0)
            if plan.ledger is not None:
                plan.ledger.start(plan.big)
            inputs = [(f"{c.end_element}.{c.end_connector}",
                       plan.index[(c.start_element, c.start_connector)], c.factor, c.offset,
                       graph.interfaces[c.end_element].unit_of(c.end_connector))
                      for c in system.connections]
            rec.begin(plan.names, plan.units_of, inputs, t0, t_end,
                      _uniform_step(self.algorithm, self.step))
            self._chunk_t = np.empty(rec.chunk_rows)
            self._chunk = np.empty((rec.chunk_rows, len(plan.names)))
            self._chunk_n = 0
            self._record(t0)
            can_roll_back = all(i.can_get_set_state for i in graph.interfaces.values())
            explicit = ExplicitStepper(plan, self.algorithm, self.extrapolation, can_roll_back)
            if self.algorithm == "adaptive":
                steps, rejected, notes = self._run_adaptive(plan, explicit, t0, t_end, bar)
                counted = "adaptive_jumps"
            else:
                steps, rejected = self._run_fixed(plan, implicit or explicit, t0, t_end, bar)
            self._flush()
            wall = _time.perf_counter() - wall0
            messages = {n: list(i.messages) for n, i in pool.instances.items() if i.messages}
            if notes:
                n_bad = plan.stats[counted]
                messages["master"] = notes + ([f"... {n_bad - len(notes)} more"]
                                              if n_bad > len(notes) else [])
            rough = explicit.rough() if implicit is None else []
            if rough:
                plan.stats["extrapolation_rough"] = {name: ratio for name, ratio, _ in rough}
                messages.setdefault("master", []).extend(
                    f"extrapolation {self.extrapolation}: {name} (into {', '.join(feeds)}) is "
                    f"rough at this step: a straight line through its last two values missed "
                    f"its next one by {ratio:.2f} times its change over the step, so holding "
                    "its value predicted it better than extrapolating did"
                    for name, ratio, feeds in rough)
            times, values = rec.arrays()
            ledger = plan.ledger.report(rec.first_last()) if plan.ledger is not None else None
        finally:
            self._stop[0] = 0
            self._chunk = self._chunk_t = None
            bar.close()
            pool.close()
            self.shutdown_errors = pool.shutdown_errors
        return Result(
            system=system.name, time=times, values=values, units=dict(rec.units),
            algorithm=self.algorithm, step=self.step, extrapolation=self.extrapolation,
            tol=self.tol, accepted_steps=steps, rejected_steps=rejected,
            step_sizes=np.diff(times) if len(times) > 1 else np.zeros(0),
            ledger=ledger, order=list(graph.order),
            loops=[lp.describe() for lp in graph.loops], loop_stats=dict(plan.stats),
            wall_time=wall, messages=messages, parameters=self._parameters(graph),
            partial=self._partial, recording=rec,
        )

    # ---------------------------------------------------------------- setup
    def _graph(self):
        """The dependency graph; without feed-through every output is read after its step."""
        interfaces = None
        if not self.feedthrough:
            # Read every output right after its unit's step only, as libcosim's fixed-step
            # algorithm does: no unit is re-evaluated when its inputs change in between.
            interfaces = {}
            for c in self.system.components:
                iface = read_interface(c)
                interfaces[c.name] = dataclasses.replace(
                    iface, feedthrough={o: frozenset() for o in iface.feedthrough})
        # The adaptive scheme steps sources first: its step doubling compares steps whose
        # inputs include a source's end-of-step value, so that a change of a source late
        # in a step (a force step, a road's kink) is seen in that step; with the values at
        # the start of the step it would fall between the two halves unseen.
        return DependencyGraph(self.system, interfaces,
                               sources_last=self.algorithm != "adaptive")

    def _check_capabilities(self, graph, t0, t_end):
        """Refuse units that cannot do what the chosen scheme asks of them."""
        if self.algorithm == "adaptive":
            missing = [n for n, i in graph.interfaces.items() if not i.can_get_set_state]
            if missing:
                raise CouplingError(
                    "algorithm 'adaptive' rolls steps back with fmi2GetFMUstate/fmi2SetFMUstate, "
                    "but canGetAndSetFMUstate is false for " + ", ".join(map(repr, missing)))
        if self.algorithm == "adaptive" or not math.isclose(
                (t_end - t0) / self.step, round((t_end - t0) / self.step), rel_tol=0, abs_tol=1e-9):
            fixed = [n for n, i in graph.interfaces.items() if not i.can_handle_variable_step]
            if fixed:
                raise CouplingError(
                    "a variable communication step is needed, but "
                    "canHandleVariableCommunicationStepSize is false for " + ", ".join(fixed))

    def _parameters(self, graph):
        """Component name -> its parameters' values (declared start values, then the system's)."""
        parameters = {}
        for comp in self.system.components:
            iface = graph.interfaces[comp.name]
            par = {n: info[4] for n, info in iface.variables.items() if info[2] == "parameter"}
            par.update(comp.parameters)
            parameters[comp.name] = par
        return parameters

    # ------------------------------------------------------------ recording
    def _record(self, t, row=None):
        """Append the communication point ``t`` (``row``, default the output buffer)."""
        i = self._chunk_n
        self._chunk[i] = self._plan.big_np if row is None else row
        self._chunk_t[i] = t
        self._chunk_n = i + 1
        if i + 1 == len(self._chunk_t):
            self._flush()

    def _flush(self):
        """Hand the collected points to the recorder."""
        n = self._chunk_n
        if n:
            self._rec.write(self._chunk_t[:n], self._chunk[:n])
            self._chunk_n = 0

    def _stopped(self, t):
        """Note that the run stops at ``t`` on request (see :meth:`request_stop`)."""
        self._partial = (f"interrupted at t = {t:.6g} s of {self._t_end:g} s; the figures "
                         "cover the steps done before")

    # ----------------------------------------------------------------- runs
    def _run_fixed(self, plan, stepper, t0, t_end, bar):
        """Fixed steps of ``self.step`` (a shorter last one if needed); ``(steps, 0)``."""
        h = self.step
        n = int(math.floor((t_end - t0) / h + 1e-9))
        last = t_end - (t0 + n * h)
        extra = 1 if last > 1e-9 * max(1.0, abs(t_end)) else 0
        batch = stepper.batch(PROGRESS_EVERY) if isinstance(stepper, ExplicitStepper) else None
        if batch is not None:
            done = self._run_batches(plan, batch, t0, h, n, bar)
        else:
            done = self._run_steps(plan, stepper, t0, h, n, bar)
        if extra and done == n:
            if self._stop[0]:
                self._stopped(t0 + n * h)
            else:
                stepper.step(t0 + n * h, last)
                self._record(t_end)
                done += 1
                if plan.ledger is not None:
                    plan.ledger.step(last)
        bar.update(t0 + done * h if done <= n else t_end)
        return done, 0

    def _run_steps(self, plan, stepper, t0, h, n, bar):
        """Steps ``0 .. n - 1`` one :meth:`step` call each; the number done."""
        ledger = plan.ledger
        big_np = plan.big_np
        stop = self._stop
        chunk, chunk_t = self._chunk, self._chunk_t
        size = len(chunk_t)
        i = self._chunk_n
        done = 0
        try:
            for k in range(n):
                t = t0 + k * h
                if stop[0]:
                    self._stopped(t)
                    break
                stepper.step(t, h)
                chunk[i] = big_np
                chunk_t[i] = t + h
                i += 1
                if i == size:
                    self._chunk_n = i
                    self._flush()
                    i = 0
                done = k + 1
                if ledger is not None:
                    ledger.step(h)
                if k % PROGRESS_EVERY == 0:
                    bar.update(t + h)
        finally:
            self._chunk_n = i
        return done

    def _run_batches(self, plan, batch, t0, h, n, bar):
        """Steps ``0 .. n - 1`` in the kernel's batches, straight into the chunk; the number done."""
        ledger = plan.ledger
        stop = self._stop
        chunk, chunk_t = self._chunk, self._chunk_t
        size = len(chunk_t)
        done = 0
        while done < n:
            if stop[0]:
                self._stopped(t0 + done * h)
                break
            i = self._chunk_n
            m = min(n - done, size - i, batch.capacity)
            got = batch.run(t0, h, done, chunk[i:i + m], chunk_t[i:i + m], stop)
            if ledger is not None and got:
                ledger.step_many(h, batch.held_values(got), chunk[i:i + got])
            self._chunk_n = i + got
            done += got
            if self._chunk_n == size:
                self._flush()
            batch.raise_failure()
            bar.update(t0 + done * h)
        return done

    def _run_adaptive(self, plan, explicit, t0, t_end, bar):
        """Adaptive steps until ``t_end`` or a stop request; ``(accepted, rejected, notes)``."""
        stepper = AdaptiveStepper(
            plan, explicit, t0, t_end, self.step, min_step=self.min_step,
            max_step=self.max_step, tol=self.tol, atol=self.atol, energy_atol=self.energy_atol,
            error_estimate=self.error_estimate, safety=self.safety, record=self._record)
        while stepper.status == "running":
            if self._stop[0]:
                self._stopped(stepper.t)
                break
            message = stepper.step()
            if stepper.status == "failed":
                raise CouplingError(message)
            bar.update(stepper.t)
        return stepper.accepted, stepper.rejected, stepper.notes
