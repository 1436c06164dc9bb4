"""Dependency graph of a co-simulation system: step order and algebraic loops.

Two graphs are built from the FMUs' ``ModelStructure`` and the system's
connections:

*variable graph*
    nodes are ports ``(component, variable)``; a connection gives the edge
    ``start -> end``; inside a unit, an output that depends *directly* on an
    input (its ``<Outputs><Unknown dependencies=...>`` lists the input; a
    missing ``dependencies`` attribute means "depends on every input", as the
    FMI 2.0 standard says) gives the edge ``input -> output``.  A cycle in
    this graph is an **algebraic loop**: the outputs at a communication point
    depend on themselves through direct feed-through, so the master has to
    solve for them.

*unit graph*
    nodes are components; ``A -> B`` when an output of ``A`` is connected to
    an input ``u`` of ``B`` and an output of ``B`` that is itself connected
    onward depends directly on ``u`` (``B`` needs ``A``'s new value before it
    can hand on a consistent one).  Its topological order is the
    **Gauss-Seidel order**: a unit whose outputs do not depend directly on
    its inputs has no incoming edge and goes first.  Among units that are
    free to go, sources (units with no connected input) go last, so that
    their consumers step from the sources' values at the start of the step
    (a source feeds no loop, so Gauss-Seidel gains nothing from its new
    values), or first for the adaptive scheme (``sources_last=False``);
    otherwise the order of declaration in the system is kept.

Strongly connected components are found with Tarjan's algorithm; components
of the unit graph that contain an algebraic loop become *loop blocks*, which
the master steps together and then solves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shockfmu.errors import CouplingError

__all__ = [
    "AlgebraicLoop",
    "Block",
    "DependencyGraph",
    "UnitInterface",
    "declared_bound",
    "read_interface",
    "strongly_connected_components",
]


@dataclass
class UnitInterface:
    """What the master needs to know of one FMU, read from its modelDescription.

    Attributes
    ----------
    name : str
        Component name in the system.
    source : str
        Path of the ``.fmu`` file.
    model_identifier, guid : str
        Co-simulation model identifier and GUID.
    variables : dict
        Variable name -> ``(value_reference, type, causality, unit, start)``.
    inputs, outputs : list of str
        Names of the variables with causality input / output, in
        modelDescription order.
    feedthrough : dict
        Output name -> frozenset of the input names it depends on directly.
    can_get_set_state : bool
        ``canGetAndSetFMUstate`` of the ``CoSimulation`` element.
    can_handle_variable_step : bool
        ``canHandleVariableCommunicationStepSize``.
    ranges : dict
        Input name -> ``(min, max)`` declared [input unit]; ``-inf``, ``inf``
        where the modelDescription declares none.
    rates : dict
        Input name -> the input it is declared the derivative of (FMI's
        ``derivative`` attribute on an input): the unit ramps that input over
        a step from its value at the start, ``value + rate tau``.
    """

    name: str
    source: str
    model_identifier: str
    guid: str
    variables: dict = field(default_factory=dict)
    inputs: list = field(default_factory=list)
    outputs: list = field(default_factory=list)
    feedthrough: dict = field(default_factory=dict)
    can_get_set_state: bool = False
    can_handle_variable_step: bool = True
    ranges: dict = field(default_factory=dict)
    rates: dict = field(default_factory=dict)

    def unit_of(self, variable):
        """Declared unit symbol of ``variable`` (``None`` when it has none).

        Parameters
        ----------
        variable : str
            Variable name.

        Returns
        -------
        str or None
            The unit symbol.
        """
        return self.variables[variable][3]

    def has_feedthrough(self):
        """Whether any output depends directly on an input.

        Returns
        -------
        bool
            True when some output is declared to depend on an input.
        """
        return any(self.feedthrough.values())


def read_interface(component):
    """Read the :class:`UnitInterface` of a :class:`~shockfmu.ssp.model.Component`.

    Parameters
    ----------
    component : shockfmu.ssp.model.Component
        Its ``source`` must be an FMI 2.0 co-simulation FMU.

    Returns
    -------
    UnitInterface

    Raises
    ------
    CouplingError
        If the file is missing or not an FMI 2.0 co-simulation FMU.
    """
    from fmpy import read_model_description

    try:
        md = read_model_description(str(component.source), validate=False)
    except Exception as exc:  # a broken file: say which component it is
        raise CouplingError(
            f"component {component.name!r}: cannot read {component.source}: "
            f"{type(exc).__name__}: {exc}"
        ) from exc
    if md.fmiVersion != "2.0" or md.coSimulation is None:
        raise CouplingError(
            f"component {component.name!r}: {component.source} is not an FMI 2.0 "
            f"co-simulation FMU (fmiVersion {md.fmiVersion!r})"
        )
    cs = md.coSimulation
    iface = UnitInterface(
        name=component.name,
        source=str(component.source),
        model_identifier=cs.modelIdentifier,
        guid=md.guid,
        can_get_set_state=bool(cs.canGetAndSetFMUstate),
        can_handle_variable_step=bool(cs.canHandleVariableCommunicationStepSize),
    )
    for v in md.modelVariables:
        unit = getattr(v, "unit", None)
        if unit is None and getattr(v, "declaredType", None) is not None:
            unit = getattr(v.declaredType, "unit", None)
        iface.variables[v.name] = (v.valueReference, v.type, v.causality, unit, v.start)
        if v.causality == "input":
            iface.inputs.append(v.name)
            iface.ranges[v.name] = (declared_bound(component, v, "min", -math.inf),
                                    declared_bound(component, v, "max", math.inf))
            of = getattr(v, "derivative", None)
            if of is not None and of.causality == "input" and of is not v:
                iface.rates[v.name] = of.name
        elif v.causality == "output":
            iface.outputs.append(v.name)
    declared = {}
    for unknown in md.outputs:
        deps = unknown.dependencies
        if deps is None:  # FMI 2.0: no attribute = depends on every known
            direct = frozenset(iface.inputs)
        else:
            direct = frozenset(d.name for d in deps if d.causality == "input")
        declared[unknown.variable.name] = direct
    for name in iface.outputs:
        # An output missing from <Outputs> is a broken modelDescription; be safe.
        iface.feedthrough[name] = declared.get(name, frozenset(iface.inputs))
    return iface


def declared_bound(component, v, which, default):
    """Declared ``min`` or ``max`` of variable ``v`` (or of its type) as a float.

    Parameters
    ----------
    component : shockfmu.ssp.ssd.Component
        The component (its ``name`` and ``source`` for the message).
    v : fmpy.model_description.ScalarVariable
        The variable.
    which : {"min", "max"}
        The attribute.
    default : float
        The value when neither the variable nor its type declares one [its unit].

    Returns
    -------
    float
        The bound [the variable's unit].

    Raises
    ------
    CouplingError
        When the declared text is not a number.
    """
    text = getattr(v, which, None)
    if text is None and getattr(v, "declaredType", None) is not None:
        text = getattr(v.declaredType, which, None)
    if text is None:
        return default
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if math.isnan(value):
        raise CouplingError(f"component {component.name!r}: {component.source}: variable "
                            f"{v.name!r} declares {which} = {text!r}, not a number")
    return value


def strongly_connected_components(nodes, successors):
    """Tarjan's strongly connected components, iteratively.

    Parameters
    ----------
    nodes : iterable
        Graph nodes (hashable), in the order to visit them.
    successors : mapping
        Node -> iterable of successor nodes.

    Returns
    -------
    list of list
        The components in reverse topological order (a component comes
        before every component that has an edge into it); nodes inside a
        component keep their discovery order.

    Examples
    --------
    >>> strongly_connected_components("abc", {"a": "b", "b": "a", "c": "a"})
    [['a', 'b'], ['c']]
    """
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(successors.get(root, ())))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            advanced = False
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(successors.get(nxt, ()))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    n = stack.pop()
                    on_stack.discard(n)
                    comp.append(n)
                    if n == node:
                        break
                out.append(sorted(comp, key=index.__getitem__))
    return out


@dataclass(frozen=True)
class AlgebraicLoop:
    """A cycle of direct feed-through through one or more units.

    Attributes
    ----------
    units : tuple of str
        Components in the loop, in Gauss-Seidel order.
    ports : tuple of (str, str)
        Every ``(component, variable)`` on the loop.
    connections : tuple of int
        Indices (into ``system.connections``) of the connections inside the
        loop: their end values are the unknowns the master solves for.
    """

    units: tuple
    ports: tuple
    connections: tuple

    def describe(self):
        """One line: the units and the ports of the loop.

        Returns
        -------
        str
            ``"algebraic loop through A, B (A.y, B.u)"``.
        """
        ports = ", ".join(f"{c}.{v}" for c, v in self.ports)
        return f"algebraic loop through {', '.join(self.units)} ({ports})"


@dataclass(frozen=True)
class Block:
    """Units the master steps together: one unit, or the units of a cycle.

    ``loop`` is the :class:`AlgebraicLoop` solved after the block is stepped,
    or ``None``.
    """

    units: tuple
    loop: AlgebraicLoop | None = None


class DependencyGraph:
    """Step order and algebraic loops of a system.

    Parameters
    ----------
    system : shockfmu.ssp.model.System
        Components and connections.
    interfaces : dict, optional
        Component name -> :class:`UnitInterface`; read from the FMUs when not
        given.
    sources_last : bool
        Step sources (units with no connected input) after the units they
        feed, so that these step from the sources' values at the start of the
        step (the default); ``False`` steps them first, so that the units
        they feed hold their values at the end of the step (the adaptive
        scheme: its step doubling then sees a source's change anywhere in
        the step), except a ramped pair (:data:`shockfmu.cosim.plan.RAMPED`),
        which the schemes hold at its start in either order.

    Attributes
    ----------
    interfaces : dict
        Component name -> :class:`UnitInterface`.
    blocks : list of Block
        The Gauss-Seidel order, blocks of cyclic units kept together.
    order : list of str
        Component names in Gauss-Seidel order.
    loops : list of AlgebraicLoop
        Every algebraic loop (empty when there is none).

    Raises
    ------
    CouplingError
        Listing every problem of the connections: unknown components or
        variables, wrong causality, non-Real types, inputs driven twice.

    Examples
    --------
    A unit with no feed-through (``car``) goes before one whose output depends
    on its input (``damper``):

    >>> from shockfmu.ssp.model import System, Component, Connection
    >>> car = UnitInterface("car", "car.fmu", "Car", "{0}",
    ...     variables={"F": (0, "Real", "input", "N", 0.0),
    ...                "v": (1, "Real", "output", "m/s", None)},
    ...     inputs=["F"], outputs=["v"], feedthrough={"v": frozenset()})
    >>> damper = UnitInterface("damper", "d.fmu", "D", "{1}",
    ...     variables={"v": (0, "Real", "input", "m/s", 0.0),
    ...                "F": (1, "Real", "output", "N", None)},
    ...     inputs=["v"], outputs=["F"], feedthrough={"F": frozenset({"v"})})
    >>> system = System("s", [Component("damper", "d.fmu"), Component("car", "car.fmu")],
    ...     [Connection("car", "v", "damper", "v"), Connection("damper", "F", "car", "F")])
    >>> g = DependencyGraph(system, {"car": car, "damper": damper})
    >>> g.order, g.loops
    (['car', 'damper'], [])
    """

    def __init__(self, system, interfaces=None, sources_last=True):
        self.system = system
        self.sources_last = bool(sources_last)
        names = [c.name for c in system.components]
        if interfaces is None:
            interfaces = {c.name: read_interface(c) for c in system.components}
        self.interfaces = interfaces
        self._check(names)
        self.declared = names
        self._variable_graph()
        self._unit_graph()

    # ------------------------------------------------------------ validation
    def _check(self, names):
        problems = []
        seen = set()
        for n in names:
            if n in seen:
                problems.append(f"component name {n!r} is used twice")
            seen.add(n)
        driven = {}
        for k, c in enumerate(self.system.connections):
            where = f"connection {k} ({c.start_element}.{c.start_connector} -> " \
                    f"{c.end_element}.{c.end_connector})"
            for role, elem, var, causalities in (
                ("start", c.start_element, c.start_connector, ("output",)),
                ("end", c.end_element, c.end_connector, ("input",)),
            ):
                iface = self.interfaces.get(elem)
                if iface is None:
                    problems.append(f"{where}: no component {elem!r}")
                    continue
                info = iface.variables.get(var)
                if info is None:
                    problems.append(f"{where}: {elem!r} has no variable {var!r}")
                    continue
                if info[2] not in causalities:
                    problems.append(f"{where}: {elem}.{var} has causality {info[2]}, "
                                    f"the {role} of a connection must be an {causalities[0]}")
                if info[1] != "Real":
                    problems.append(f"{where}: {elem}.{var} is {info[1]}; only Real "
                                    "variables can be connected")
            key = (c.end_element, c.end_connector)
            if key in driven:
                problems.append(f"{where}: {key[0]}.{key[1]} is already driven by "
                                f"connection {driven[key]}")
            driven.setdefault(key, k)
        if problems:
            raise CouplingError("invalid system " + repr(self.system.name) + ":\n  "
                                + "\n  ".join(problems))

    # ----------------------------------------------------------- the graphs
    def _variable_graph(self):
        succ = {}
        nodes = []

        def add(node):
            if node not in succ:
                succ[node] = []
                nodes.append(node)

        for c in self.system.connections:
            a, b = (c.start_element, c.start_connector), (c.end_element, c.end_connector)
            add(a)
            add(b)
            succ[a].append(b)
        for name in self.declared:
            iface = self.interfaces[name]
            for out, deps in iface.feedthrough.items():
                for inp in deps:
                    if (name, inp) in succ:  # only connected inputs matter
                        add((name, out))
                        succ[(name, inp)].append((name, out))
        self._vsucc = succ
        loops = []
        conn_index = {}
        for k, c in enumerate(self.system.connections):
            conn_index.setdefault((c.start_element, c.start_connector), []).append(
                (k, (c.end_element, c.end_connector)))
        for comp in strongly_connected_components(nodes, succ):
            members = set(comp)
            if len(comp) == 1 and comp[0] not in succ.get(comp[0], ()):
                continue
            units = []
            for unit, _ in comp:
                if unit not in units:
                    units.append(unit)
            conns = tuple(sorted(k for node in comp for k, end in conn_index.get(node, ())
                                 if end in members))
            loops.append(AlgebraicLoop(tuple(units), tuple(comp), conns))
        self._raw_loops = loops

    def _unit_graph(self):
        connected_outputs = {(c.start_element, c.start_connector)
                             for c in self.system.connections}
        succ = {n: [] for n in self.declared}
        for c in self.system.connections:
            a, b = c.start_element, c.end_element
            iface = self.interfaces[b]
            needs = any(c.end_connector in deps and (b, out) in connected_outputs
                        for out, deps in iface.feedthrough.items())
            if needs and b not in succ[a]:
                succ[a].append(b)
        self.unit_successors = succ
        rank = {n: i for i, n in enumerate(self.declared)}
        comps = strongly_connected_components(self.declared, succ)
        comp_of = {}
        for i, comp in enumerate(comps):
            for n in comp:
                comp_of[n] = i
        # Kahn's algorithm on the condensation, lowest declaration rank first.
        indeg = [0] * len(comps)
        csucc = [set() for _ in comps]
        for a, bs in succ.items():
            for b in bs:
                ca, cb = comp_of[a], comp_of[b]
                if ca != cb and cb not in csucc[ca]:
                    csucc[ca].add(cb)
                    indeg[cb] += 1
        # Sources (no connected input) last, unless a unit needs their new values:
        # their consumers then step from the sources' values at the start of the
        # step, which is what FMI 2.0 means by an input set before fmi2DoStep(t, h)
        # and what a unit that extrapolates an input with its rate (the quarter car's
        # road, z_r + dz_r tau) needs; a source's value at the end of the step ran
        # such a unit one step ahead (tests/cosim/test_source_order.py; a unit that
        # declares the rate, as the quarter car does, is held at the start in any
        # order). With sources_last False, first. Otherwise the order of declaration.
        fed = {c.end_element for c in self.system.connections}
        late = 1 if self.sources_last else -1
        key = [(late if not any(n in fed for n in comp) else 0, min(rank[n] for n in comp))
               for comp in comps]
        ready = sorted((i for i in range(len(comps)) if indeg[i] == 0), key=key.__getitem__)
        ordered = []
        while ready:
            i = ready.pop(0)
            ordered.append(i)
            for j in csucc[i]:
                indeg[j] -= 1
                if indeg[j] == 0:
                    ready.append(j)
            ready.sort(key=key.__getitem__)

        def within(comp):
            # Inside a cycle: units whose outputs have no feed-through first.
            return sorted(comp, key=lambda n: (self.interfaces[n].has_feedthrough(), rank[n]))

        blocks = []
        loops_by_unit = {}
        for loop in self._raw_loops:
            for u in loop.units:
                loops_by_unit.setdefault(u, []).append(loop)
        final_loops = []
        for i in ordered:
            units = tuple(within(comps[i]))
            loops = []
            for u in units:
                for lp in loops_by_unit.get(u, ()):
                    if lp not in loops:
                        loops.append(lp)
            if not loops:
                blocks.append(Block(units))
                continue
            # Several cycles through the same units are solved as one loop.
            members = {u for lp in loops for u in lp.units}
            ports = tuple(dict.fromkeys(p for lp in loops for p in lp.ports))
            conns = tuple(sorted({k for lp in loops for k in lp.connections}))
            merged = AlgebraicLoop(tuple(u for u in units if u in members), ports, conns)
            final_loops.append(merged)
            blocks.append(Block(units, merged))
        self.blocks = blocks
        self.order = [u for b in blocks for u in b.units]
        self.loops = final_loops

    # ------------------------------------------------------------ reporting
    def describe(self):
        """A short report: the Gauss-Seidel order and every algebraic loop.

        Returns
        -------
        str
        """
        lines = ["Gauss-Seidel order: " + " -> ".join(self.order)]
        for name in self.order:
            iface = self.interfaces[name]
            ft = sorted(f"{o}({', '.join(sorted(d))})" for o, d in iface.feedthrough.items() if d)
            lines.append(f"  {name}: " + ("direct feed-through " + ", ".join(ft) if ft
                                          else "no direct feed-through"))
        if self.loops:
            for lp in self.loops:
                lines.append("  " + lp.describe())
        else:
            lines.append("  no algebraic loops")
        return "\n".join(lines)
