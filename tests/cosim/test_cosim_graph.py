"""Dependency graph: Gauss-Seidel order from the ModelStructure, algebraic loops."""

import pytest

from unit_fmus import build_test_fmus

from shockfmu.cosim.graph import DependencyGraph, UnitInterface, read_interface
from shockfmu.errors import CouplingError
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.model import Component, Connection, System


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    paths = build_test_fmus(tmp_path_factory.getbasetemp() / "cosim_test_fmus")
    paths["viscous"] = ensure_built(["viscous"])["viscous"]
    return paths


def iface(name, inputs, outputs, feedthrough):
    """A UnitInterface without an FMU file (for graph-only tests)."""
    variables = {n: (i, "Real", "input", None, 0.0) for i, n in enumerate(inputs)}
    variables.update({n: (len(inputs) + i, "Real", "output", None, None)
                      for i, n in enumerate(outputs)})
    return UnitInterface(name, f"{name}.fmu", name, "{0}", variables, list(inputs),
                         list(outputs), {o: frozenset(feedthrough.get(o, ())) for o in outputs})


def absorber_vehicle(fmus, vehicle="mass_spring", absorber_first=True):
    comps = [Component("absorber", str(fmus["viscous"])), Component("mass", str(fmus[vehicle]))]
    if not absorber_first:
        comps.reverse()
    return System("absorber + mass", comps, [
        Connection("mass", "x", "absorber", "x"),
        Connection("mass", "v", "absorber", "v"),
        Connection("absorber", "F", "mass", "F"),
    ])


def test_read_interface_takes_dependencies_from_model_structure(fmus):
    # viscous.fmu declares F(v, x, R_*) and cumulative energies without
    # dependencies (shockfmu.physics.ports); the test mass declares a(F, F_ext).
    absorber = read_interface(Component("absorber", str(fmus["viscous"])))
    assert {"x", "v", "R_load"} <= absorber.feedthrough["F"]
    assert absorber.feedthrough["E_mech"] == frozenset()
    assert absorber.unit_of("F") == "N"
    assert absorber.can_get_set_state
    mass = read_interface(Component("mass", str(fmus["mass_spring"])))
    assert mass.feedthrough == {"x": frozenset(), "v": frozenset(),
                                "a": frozenset({"F", "F_ext"}), "E": frozenset()}


@pytest.mark.parametrize("absorber_first", [True, False], ids=["declared-first", "declared-last"])
def test_unit_without_feedthrough_goes_first(fmus, absorber_first):
    # The mass's x and v depend only on its state; the absorber's F depends on v.
    g = DependencyGraph(absorber_vehicle(fmus, absorber_first=absorber_first))
    assert g.order == ["mass", "absorber"]
    assert g.loops == []
    assert "no algebraic loops" in g.describe()


def test_chain_is_ordered_topologically():
    # c(y depends on u) <- b(y depends on u) <- a(no feed-through), declared backwards.
    ifaces = {
        "c": iface("c", ["u"], ["y"], {"y": ["u"]}),
        "b": iface("b", ["u"], ["y"], {"y": ["u"]}),
        "a": iface("a", ["u"], ["y"], {}),
    }
    system = System("chain", [Component(n, f"{n}.fmu") for n in "cba"], [
        Connection("a", "y", "b", "u"), Connection("b", "y", "c", "u"),
        Connection("c", "y", "a", "u"),
    ])
    g = DependencyGraph(system, ifaces)
    assert g.order == ["a", "b", "c"]
    assert g.loops == []


def test_sources_go_after_other_free_units():
    ifaces = {
        "car": iface("car", ["z"], ["x"], {}),
        "road": iface("road", [], ["z"], {}),
    }
    system = System("s", [Component("car", "car.fmu"), Component("road", "road.fmu")],
                    [Connection("road", "z", "car", "z")])
    assert DependencyGraph(system, ifaces).order == ["car", "road"]


def test_algebraic_loop_is_detected_with_its_ports(fmus):
    # compliant_mass: v depends directly on F, and the absorber's F on v.
    g = DependencyGraph(absorber_vehicle(fmus, vehicle="compliant_mass"))
    assert len(g.loops) == 1
    loop = g.loops[0]
    assert set(loop.units) == {"absorber", "mass"}
    assert {("mass", "v"), ("absorber", "v"), ("absorber", "F"), ("mass", "F")} <= set(loop.ports)
    assert len(loop.connections) == 2  # mass.v -> absorber.v and absorber.F -> mass.F
    assert "algebraic loop through" in g.describe()


def test_feedthrough_to_an_unconnected_output_is_not_a_loop():
    # b's z depends on u, but z is not connected: no loop, and a goes first.
    ifaces = {
        "a": iface("a", ["u"], ["y"], {"y": ["u"]}),
        "b": iface("b", ["u"], ["y", "z"], {"z": ["u"]}),
    }
    system = System("s", [Component("a", "a.fmu"), Component("b", "b.fmu")],
                    [Connection("b", "y", "a", "u"), Connection("a", "y", "b", "u")])
    g = DependencyGraph(system, ifaces)
    assert g.loops == []
    assert g.order == ["b", "a"]


def test_connection_problems_are_all_listed():
    ifaces = {"a": iface("a", ["u"], ["y"], {}), "b": iface("b", ["u"], ["y"], {})}
    system = System("bad", [Component("a", "a.fmu"), Component("b", "b.fmu")], [
        Connection("a", "nope", "b", "u"),
        Connection("a", "y", "b", "u"),
        Connection("b", "u", "a", "u"),
        Connection("c", "y", "a", "u"),
    ])
    with pytest.raises(CouplingError) as info:
        DependencyGraph(system, ifaces)
    text = str(info.value)
    assert "'a' has no variable 'nope'" in text
    assert "b.u has causality input" in text
    assert "no component 'c'" in text
    assert "already driven" in text
