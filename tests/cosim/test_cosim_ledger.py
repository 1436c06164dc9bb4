"""Energy ledger on a viscous absorber + mass-spring 'vehicle'."""

import ctypes

import numpy as np
import pytest

from unit_fmus import build_test_fmus

from shockfmu.cosim import Master
from shockfmu.cosim.graph import read_interface
from shockfmu.cosim.ledger import EnergyLedger, PowerBond, find_bonds
from shockfmu.fmu.build import ensure_built
from shockfmu.ssp.model import Component, Connection, System

T = 2.0  # [s]: the mass (250 kg, 15.8 kN/m, 1.26 Hz) rings down for 2.5 periods


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    paths = build_test_fmus(tmp_path_factory.getbasetemp() / "cosim_test_fmus")
    paths["viscous"] = ensure_built(["viscous"])["viscous"]
    return paths


def ring_down(fmus, with_x=True):
    """The mass starts 50 mm from rest; a 500 N s/m viscous absorber damps it."""
    conns = [Connection("mass", "v", "absorber", "v"), Connection("absorber", "F", "mass", "F")]
    if with_x:
        conns.insert(0, Connection("mass", "x", "absorber", "x"))
    return System("ring-down", [
        Component("absorber", str(fmus["viscous"]),
                  parameters={"c_rebound": 500.0, "c_jounce": 500.0}),
        Component("mass", str(fmus["mass_spring"]), parameters={"x0": 0.05}),
    ], conns)


def test_bonds_are_found_from_the_port_names(fmus):
    system = ring_down(fmus)
    ifaces = {c.name: read_interface(c) for c in system.components}
    assert find_bonds(system, ifaces) == [PowerBond("absorber", "mass", "F", "v", "x")]
    system = ring_down(fmus, with_x=False)
    assert find_bonds(system, ifaces)[0].vehicle_position is None


@pytest.fixture(scope="module", params=["gauss-seidel", "jacobi"])
def run(fmus, request):
    return Master(ring_down(fmus), algorithm=request.param, step=1e-3).run(T, progress=False)


def test_absorber_ledger_closes(run):
    # Absorber: E_mech = E_harvested + E_loss + dE_stored; a viscous absorber
    # without rack mass stores nothing and harvests nothing.
    e = run.ledger.entries[0]
    assert e.E_harvested == pytest.approx(0.0, abs=1e-12)
    assert e.E_mech == pytest.approx(e.E_harvested + e.E_loss, rel=1e-9)
    assert e.E_stored == pytest.approx(0.0, abs=1e-9 * e.E_mech)


def test_coupling_integral_matches_the_absorber(run):
    # F is read after the step with v held, which is exact for a memoryless absorber.
    e = run.ledger.entries[0]
    assert e.E_coupling == pytest.approx(e.E_mech, rel=1e-9)
    assert e.closure == pytest.approx(0.0, abs=1e-9 * e.E_mech)


def test_vehicle_side_is_the_energy_the_mass_lost(run):
    # The test mass is stepped exactly with F held, so F_used (x1 - x0) is
    # exactly its loss of k x^2/2 + m v^2/2.
    e = run.ledger.entries[0]
    assert run["mass.E"][0] == pytest.approx(0.5 * 15825.0 * 0.05 ** 2, rel=1e-12)  # at rest
    lost = run["mass.E"][0] - run["mass.E"][-1]
    assert e.E_vehicle == pytest.approx(lost, rel=1e-9)


def test_interface_residual_is_small_and_vanishes_with_the_step(fmus):
    # The residual is the energy the explicit coupling creates or destroys.
    # Step by step it is O(h^2) (so its sum of magnitudes is O(h)); over the
    # ring-down it largely cancels (measured: the net residual falls 4x when
    # h is halved, the sum of magnitudes 2x).
    net, gross = [], []
    for h in (2e-3, 1e-3):
        r = Master(ring_down(fmus), step=h).run(T, progress=False)
        e = r.ledger.entries[0]
        net.append(abs(e.interface_residual))
        gross.append(e.interface_residual_abs)
        assert gross[-1] < 0.02 * e.E_mech
    assert gross[0] / gross[1] == pytest.approx(2.0, rel=0.1)
    assert net[0] / net[1] > 3.0


def test_ledger_without_position_uses_the_trapezoid(fmus):
    r = Master(ring_down(fmus, with_x=False), step=1e-3).run(T, progress=False)
    e = r.ledger.entries[0]
    lost = r["mass.E"][0] - r["mass.E"][-1]
    assert e.E_vehicle == pytest.approx(lost, rel=1e-3)
    assert "energy ledger" in r.ledger.format()
    assert r.ledger.as_dict()["total"]["E_mech"] == pytest.approx(e.E_mech)


def test_ledger_closure_counts_the_stored_energy(fmus):
    # A 20 kg rack moving with the mass holds kinetic energy when the run stops at 0.2 s
    # (the mass is still fast): E_stored is over a tenth of E_mech, so a closure that
    # forgot it would be off by that much. The coupling integral is the port's energy,
    # which is the booked E_mech step by step.
    system = ring_down(fmus)
    system.components[0].parameters["m_rack"] = 20.0
    r = Master(system, step=1e-3).run(0.2, progress=False)
    e = r.ledger.entries[0]
    assert e.E_stored > 0.1 * e.E_mech
    assert abs(e.closure) < 0.01 * e.E_mech
    assert e.E_coupling == pytest.approx(e.E_harvested + e.E_loss + e.E_stored, rel=1e-6)


class _Held:
    """What the ledger reads of a compiled unit: port names and the last step's values."""

    def __init__(self, name, in_names, out_names):
        self.name, self.in_names, self.out_names = name, in_names, out_names
        self.step_in = self.step_out = None


@pytest.mark.parametrize("position", [True, False])
def test_the_batch_booking_adds_what_step_by_step_booking_adds(position):
    # The kernel's batches book n steps at once (EnergyLedger.step_many); they must add
    # the same terms in the same order as n calls of step, to the last bit, and carry
    # the last coupled values from one batch to the next.
    rng = np.random.default_rng(7)
    n, h = 300, 2.5e-5
    absorber = _Held("a", ["x", "v", "R_load"], ["F", "P"])
    vehicle = _Held("car", ["F_d"], ["z", "x_rel", "v_rel"])
    index = {("car", "z"): 0, ("car", "x_rel"): 1, ("car", "v_rel"): 2}
    bond = PowerBond("a", "car", "F_d", "v_rel", "x_rel" if position else None)
    held_in = rng.normal(size=(n, 3))
    held_out = rng.normal(size=(n, 2)) * 1e3
    held_force = rng.normal(size=(n, 1)) * 1e3
    after = np.cumsum(rng.normal(size=(n, 3)) * 1e-3, axis=0)
    big = (ctypes.c_double * 3)(0.1, 2e-3, -0.05)  # the buffer at the start

    one, many = (EnergyLedger([bond], {"a": absorber, "car": vehicle}, index)
                 for _ in range(2))
    one.start(big)
    many.start(big)
    for k in range(n):
        absorber.step_in, absorber.step_out = list(held_in[k]), list(held_out[k])
        vehicle.step_in = list(held_force[k])
        big[:] = list(after[k])
        one.step(h)
    for rows in (slice(0, 128), slice(128, n)):
        many.step_many(h, {"a": (held_in[rows], held_out[rows]), "car": (held_force[rows], None)},
                       after[rows])
    assert (one.E_abs, one.E_veh, one.R_abs) == (many.E_abs, many.E_veh, many.R_abs)
    assert one.E_abs[0] != 0.0 and one.E_veh[0] != 0.0
