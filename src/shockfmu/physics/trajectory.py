"""Drive an absorber core over a measured trajectory, exactly as an FMU host would.

This is how ``identify`` evaluates the physics cores on data, and how a host
(fmpy, the master) drives the FMU built from the same core: the inputs are
held over each sample interval (zero-order hold) or ramp between samples
(``sampled``), every output is read at the end of the step that led to it.

Sample convention
-----------------
For samples ``(t_k, x_k, v_k)``, ``k = 0 .. n-1``:

* at ``t_0`` the inputs are set to sample 0 and the outputs evaluated
  (feed-through, the absorber at rest; with ``sampled`` the first ramp starts
  from this sample, so a host replaying a record sets it in initialisation);
* for ``k = 0 .. n-2`` the inputs are set to sample ``k + 1`` and the core
  steps from ``t_k`` over ``h_k = t_{k+1} - t_k``; the outputs then belong to
  sample ``k + 1``.

So the velocity held over ``[t_k, t_{k+1})`` is the one measured at the end
of the interval, and a feed-through term (damping, friction) is reported
with the velocity of its own sample. With ``sampled`` (the argument, or the
core's parameter) the velocity instead ramps from sample ``k`` to sample
``k + 1`` over the interval: the states are advanced with the ramp's mean
held, the outputs are those at sample ``k + 1`` with its own velocity, and the
inertia terms are the ramp's slope (a host's report divides by the interval
before that one; see :attr:`~shockfmu.physics.absorber.AbsorberBase.sampled`).
An FMU in fmpy gives the same numbers when its parameter ``sampled`` is the
same, its inputs at step ``k`` are sample ``k + 1`` and its outputs are read
after ``fmi2DoStep`` (the test ``tests/identify/test_identify_closed_loop.py``
does exactly this with the ``.ssv`` identify writes, which sets ``sampled = 1``).
"""

from shockfmu.errors import ParameterError


def drive(core, t, x, v, R_load=None, R_jounce=0.0, R_rebound=0.0, outputs=("F", "V_gen"),
          sampled=None):
    """Outputs of ``core`` along a trajectory.

    Parameters
    ----------
    core : AbsorberBase
        A freshly built (or reset) absorber core.
    t, x, v : sequence of float
        Sample times [s] (strictly increasing), extension [m] and its rate [m/s].
    R_load, R_jounce, R_rebound : float, optional
        External loads [ohm], held over the whole trajectory (``None`` keeps
        the input's start value; 0 selects ``R_load`` for a direction, see
        :func:`~shockfmu.physics.ports.external_resistance`).
    outputs : tuple of str
        Output names to return.
    sampled : bool, optional
        Drive the core as samples of a measured trajectory
        (:attr:`~shockfmu.physics.absorber.AbsorberBase.sampled`: the velocity
        ramps between samples, inertia from the interval before the sample);
        ``False`` gives exactly what an FMU host holding its inputs reads, and
        ``None`` (default) keeps the core's parameter ``sampled``. It is set
        on ``core``.

    Returns
    -------
    dict of str to list of float
        Output name to one value per sample [the output's unit].

    Raises
    ------
    ParameterError
        When an output name is unknown or the core fails to step (the
        message names the time).

    Examples
    --------
    >>> from shockfmu.physics.viscous import ViscousAbsorber
    >>> out = drive(ViscousAbsorber(c_rebound=100.0, c_jounce=100.0),
    ...             [0.0, 0.1, 0.2], [0.0, 0.01, 0.0], [0.1, 0.0, -0.1])
    >>> out["F"]
    [10.0, 0.0, -10.0]
    """
    names = [o.name for o in core.OUTPUTS]
    try:
        idx = [names.index(o) for o in outputs]
    except ValueError:
        raise ParameterError(f"outputs = {outputs!r}: the core has {names}") from None
    if sampled is not None:
        core.sampled = bool(sampled)
    inp = core.inputs
    port = core.IN  # the absorber's input table (ports.ABSORBER_IN), generated from INPUTS
    ix, iv = int(port.x), int(port.v)  # plain ints in the loop below
    if R_load is not None:
        inp[port.R_load] = float(R_load)
    inp[port.R_jounce] = float(R_jounce)
    inp[port.R_rebound] = float(R_rebound)
    t = [float(s) for s in t]
    x = [float(s) for s in x]
    v = [float(s) for s in v]
    n = len(t)
    cols = [[0.0] * n for _ in idx]
    out = core.outputs
    inp[ix], inp[iv] = x[0], v[0]
    core.evaluate()
    for c, j in zip(cols, idx):
        c[0] = out[j]
    step = core.step
    pairs = tuple(zip(cols, idx))  # (column, output index), built once for the loop
    for k in range(n - 1):
        inp[ix] = x[k + 1]
        inp[iv] = v[k + 1]
        msg = step(t[k], t[k + 1] - t[k])
        if msg:
            raise ParameterError(f"{core.NAME} core: {msg}")
        for c, j in pairs:
            c[k + 1] = out[j]
    return dict(zip(outputs, cols))
