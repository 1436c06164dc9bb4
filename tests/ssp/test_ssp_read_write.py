"""Reading, writing and packing SSP files: what goes in comes back out.

References: the SSP 1.0 rules (unit conversion start -> end first, then
``end = factor * x + offset`` of ``ssc:LinearTransformation``;
``suppressUnitConversion`` leaves only the transformation) and the unit
definitions of the baseline (``mm`` = 1e-3 m).
"""

import re
import shutil
import zipfile
from dataclasses import replace
from pathlib import Path

import pytest
from test_ssp_support import (BASE_SRC_PARAMETERS, absorber_fmus, source_fmu,  # noqa: F401
                              write_base)

from shockfmu.errors import SSPError
from shockfmu.ssp.units import KNOWN, conversion
from shockfmu.ssp import (Component, Connection, Connector, System, pack_ssp, read_ssd,
                          read_ssp, read_ssv, unpack_ssp, validate, write_ssd, write_ssv)

RTOL = 1e-12


@pytest.fixture
def base(tmp_path, source_fmu, absorber_fmus):
    return write_base(tmp_path, source_fmu, absorber_fmus["mmr"])


def approx_params(expected):
    """``expected`` with numbers compared to RTOL and everything else exactly."""
    return {k: v if isinstance(v, (str, bool)) else pytest.approx(v, rel=RTOL)
            for k, v in expected.items()}


def conn(system, end_connector):
    return next(c for c in system.connections if c.end_connector == end_connector)


def test_read_baseline_resolves_everything(base, source_fmu, absorber_fmus):
    s = read_ssd(base)
    assert s.name == "base"
    assert [c.name for c in s.components] == ["src", "abs"]
    src, ab = s.components
    assert src.source == str(source_fmu) and ab.source == str(absorber_fmus["mmr"])
    assert src.parameters == approx_params(BASE_SRC_PARAMETERS)
    assert type(src.parameters["cycles"]) is int and src.parameters["enabled"] is True
    assert src.parameter_sources == [str(base.parent / "src.ssv")]
    assert [(k.name, k.kind, k.type, k.unit) for k in ab.connectors] == [
        ("x", "input", "Real", "m"), ("v", "input", "Real", "m/s"),
        ("R_load", "input", "Real", "ohm"), ("F", "output", "Real", "N")]
    assert (s.start_time, s.stop_time, s.step_size) == (0.0, 0.05, 0.001)
    assert s.source_file == str(base)


def test_unit_conversion_mm_to_m_gives_factor_1e_3(base):
    k = conn(read_ssd(base), "x")
    assert (k.factor, k.offset) == pytest.approx((1e-3, 0.0), rel=RTOL)


def test_same_units_give_identity(base):
    k = conn(read_ssd(base), "v")
    assert (k.factor, k.offset) == (1.0, 0.0)


def test_linear_transformation_applied(base):
    k = conn(read_ssd(base), "R_load")
    assert (k.factor, k.offset) == (3.0, 1.5)


def test_linear_transformation_comes_after_unit_conversion(tmp_path, source_fmu, absorber_fmus):
    # x [m] = 2 * (1e-3 * x_mm) + 0.5
    p = write_base(tmp_path, source_fmu, absorber_fmus["mmr"], ssd_edit=(
        'endElement="abs" endConnector="x"/>',
        'endElement="abs" endConnector="x"><ssc:LinearTransformation factor="2" offset="0.5"/>'
        '</ssd:Connection>'))
    k = conn(read_ssd(p), "x")
    assert (k.factor, k.offset) == pytest.approx((2e-3, 0.5), rel=RTOL)


def test_suppress_unit_conversion_leaves_the_transformation(tmp_path, source_fmu, absorber_fmus):
    p = write_base(tmp_path, source_fmu, absorber_fmus["mmr"], ssd_edit=(
        'endElement="abs" endConnector="x"/>',
        'endElement="abs" endConnector="x" suppressUnitConversion="true">'
        '<ssc:LinearTransformation factor="0.004"/></ssd:Connection>'))
    k = conn(read_ssd(p), "x")
    assert (k.factor, k.offset) == (0.004, 0.0)


def test_affine_units_convert_with_offset():
    # degC -> K: x + 273.15; K -> degC: x - 273.15 (FMI/SSP: value_SI = factor * x + offset)
    assert conversion(KNOWN["degC"], KNOWN["K"]) == pytest.approx((1.0, 273.15), rel=RTOL)
    assert conversion(KNOWN["K"], KNOWN["degC"]) == pytest.approx((1.0, -273.15), rel=RTOL)
    assert conversion(KNOWN["km/h"], KNOWN["m/s"]) == pytest.approx((1 / 3.6, 0.0), rel=RTOL)


def test_ssv_value_converted_to_the_variable_unit(base):
    # src.ssv gives amplitude = 20 mm; the FMU variable is in m
    assert read_ssd(base).component("src").parameters["amplitude"] == pytest.approx(0.02,
                                                                                    rel=RTOL)


def test_system_level_binding_with_prefix(tmp_path, source_fmu, absorber_fmus):
    binding = ('    <ssd:ParameterBindings><ssd:ParameterBinding prefix="abs.">'
               '<ssd:ParameterValues><ssv:ParameterSet version="1.0" name="s"><ssv:Parameters>'
               '<ssv:Parameter name="m_rack"><ssv:Real value="2.5"/></ssv:Parameter>'
               '</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>'
               '</ssd:ParameterBindings>\n')
    p = write_base(tmp_path, source_fmu, absorber_fmus["mmr"],
                   ssd_edit=("    <ssd:Elements>", binding + "    <ssd:Elements>"))
    assert validate(p) == []
    assert read_ssd(p).component("abs").parameters == {"m_rack": 2.5}
    # libcosim ignores system-level bindings: the portability check says so
    assert any("system-level" in q.message for q in validate(p, portable=True))


def test_later_binding_wins(tmp_path, source_fmu, absorber_fmus):
    p = write_base(tmp_path, source_fmu, absorber_fmus["mmr"], ssd_edit=(
        '<ssv:Parameter name="frequency"><ssv:Real value="3.0"/></ssv:Parameter>',
        '<ssv:Parameter name="frequency"><ssv:Real value="3.0"/></ssv:Parameter>'
        '<ssv:Parameter name="R"><ssv:Real value="50.0"/></ssv:Parameter>'))
    assert read_ssd(p).component("src").parameters["R"] == 50.0  # inline after src.ssv's 12


def test_source_found_in_resources_folder(tmp_path, source_fmu, absorber_fmus):
    (tmp_path / "resources").mkdir()
    shutil.copy(source_fmu, tmp_path / "resources" / "src.fmu")
    p = write_base(tmp_path, "src.fmu", absorber_fmus["mmr"])
    assert read_ssd(p).component("src").source == str(tmp_path / "resources" / "src.fmu")


def strip(system):
    return replace(system, source_file=None)


@pytest.mark.parametrize("units", [True, False], ids=["units", "no-units"])
def test_round_trip_write_read(base, tmp_path, units):
    s = read_ssd(base)
    out = tmp_path / "out"
    out.mkdir()
    write_ssd(s, out / "again.ssd", units=units)
    assert validate(out / "again.ssd", portable=True) == []
    back = read_ssd(out / "again.ssd")
    assert strip(back).connections == strip(s).connections
    assert [c.parameters for c in back.components] == [c.parameters for c in s.components]
    assert [c.connectors for c in back.components] == [c.connectors for c in s.components]
    assert [c.source for c in back.components] == [c.source for c in s.components]
    assert (back.start_time, back.stop_time, back.step_size) == (0.0, 0.05, 0.001)
    # src.ssv gives amplitude in mm, which libcosim would not convert: inlined in m instead
    assert back.component("src").parameter_sources == []
    if units:
        assert strip(back) == replace(strip(s), components=[
            replace(c, parameter_sources=[]) for c in s.components])


def test_clean_ssv_stays_referenced(tmp_path, source_fmu):
    """An .ssv whose values are already in the FMU's units is referenced, not inlined."""
    write_ssv(tmp_path / "p.ssv", "p", {"amplitude": (0.03, "m"), "cycles": (4, None)})
    s = System("ref", [Component("src", str(source_fmu), parameters={"amplitude": 0.03,
                                                                     "cycles": 4},
                                 parameter_sources=[str(tmp_path / "p.ssv")])], step_size=0.01)
    write_ssd(s, tmp_path / "ref.ssd")
    text = (tmp_path / "ref.ssd").read_text()
    assert '<ssd:ParameterBinding source="p.ssv"/>' in text and "ssv:ParameterSet" not in text
    assert validate(tmp_path / "ref.ssd", portable=True) == []
    assert read_ssd(tmp_path / "ref.ssd").components == s.components


def test_only_one_binding_per_component_is_written(base, tmp_path):
    """libcosim applies only the first binding: .ssv + inline extras are merged inline."""
    out = tmp_path / "w.ssd"
    write_ssd(read_ssd(base), out)
    assert len(re.findall(r"<ssd:ParameterBinding[ >/]", out.read_text())) == 1
    # the baseline itself has two bindings on src and a unit (mm) libcosim would ignore
    messages = [p.message for p in validate(base, portable=True)]
    assert any("libcosim applies only the first" in m for m in messages)


def test_written_file_shape(base, tmp_path):
    """The details libcosim and fmpy depend on."""
    out = tmp_path / "w.ssd"
    write_ssd(read_ssd(base), out)
    text = out.read_text()
    assert "<ssd:SystemStructureDescription" in text and 'xmlns:ssc=' in text
    assert 'kind="output">' in text and '<ssc:Real unit="mm"/>' in text
    assert '<osp:FixedStepAlgorithm baseStepSize="0.001"/>' in text
    # the unit conversion is carried by the transformation, so unit-blind readers agree
    assert ('endConnector="x" suppressUnitConversion="true">' in text
            and '<ssc:LinearTransformation factor="0.001" offset="0.0"/>' in text)


def test_paths_written_relative_to_the_ssd(tmp_path, source_fmu):
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    shutil.copy(source_fmu, fmus / "a.fmu")
    (tmp_path / "ssp").mkdir()
    s = System("rel", [Component("a", str(fmus / "a.fmu"))], step_size=0.01)
    write_ssd(s, tmp_path / "ssp" / "rel.ssd")
    assert 'source="../fmus/a.fmu"' in (tmp_path / "ssp" / "rel.ssd").read_text()
    assert read_ssd(tmp_path / "ssp" / "rel.ssd").components[0].source == str(fmus / "a.fmu")


def test_write_needs_a_step_size(tmp_path, source_fmu):
    with pytest.raises(SSPError, match="step_size"):
        write_ssd(System("x", [Component("a", str(source_fmu))]), tmp_path / "x.ssd")


def test_write_refuses_connection_to_undeclared_connector(tmp_path, source_fmu):
    s = System("x", [Component("a", str(source_fmu), [Connector("v", "output")]),
                     Component("b", str(source_fmu))],
               [Connection("a", "v", "b", "nope")], step_size=0.01)
    with pytest.raises(SSPError, match="no connector b.nope"):
        write_ssd(s, tmp_path / "x.ssd")


def test_ssv_round_trip(tmp_path):
    values = {"k": (0.1, "N/m"), "n": (3, None), "on": (False, None), "name": ("a<b&c", None),
              "tiny": (1e-300, None), "big": (-2.5e12, "N")}
    write_ssv(tmp_path / "x.ssv", "set", values)
    assert read_ssv(tmp_path / "x.ssv", units=True) == values
    assert read_ssv(tmp_path / "x.ssv") == {k: v for k, (v, _) in values.items()}
    assert validate(tmp_path / "x.ssv") == []


def test_ssv_refuses_unit_on_integer(tmp_path):
    with pytest.raises(SSPError, match="only Real values have units"):
        write_ssv(tmp_path / "x.ssv", "set", {"n": (3, "m")})


def test_pack_unpack_read_ssp(base, tmp_path, source_fmu):
    ssp = pack_ssp(base, tmp_path / "base.ssp", extra_files=[base])
    with zipfile.ZipFile(ssp) as z:
        names = sorted(z.namelist())
    assert names == sorted(["SystemStructure.ssd", "resources/base.ssd", "resources/mmr.fmu",
                            f"resources/{Path(source_fmu).name}", "resources/src.ssv"])
    assert validate(ssp, portable=True) == []
    ssd = unpack_ssp(ssp, tmp_path / "unpacked")
    assert ssd == tmp_path / "unpacked" / "SystemStructure.ssd" and ssd.is_file()
    s = read_ssp(ssp, tmp_path / "extracted")
    assert s.component("abs").source == str(tmp_path / "extracted" / "resources" / "mmr.fmu")
    assert s.component("src").parameters == approx_params(BASE_SRC_PARAMETERS)
    assert s.connections == read_ssd(base).connections
    assert 'source="resources/mmr.fmu"' in ssd.read_text()


def test_builtin_millimetre_is_written_with_its_factor():
    # The SSD's ssd:Units carries the built-in definition of a unit a connector uses:
    # mm is 1e-3 m, so a connection from mm to m converts by 0.001.
    from shockfmu.ssp._xml import E, to_xml
    from shockfmu.ssp.ssv import units_element
    from shockfmu.ssp.units import KNOWN, conversion

    root = E("ssd:X", {"xmlns:ssd": "urn:ssd", "xmlns:ssc": "urn:ssc"})
    root.add(units_element("ssd:Units", ["mm"], {}))
    text = " ".join(to_xml(root).split())
    assert '<ssc:Unit name="mm"> <ssc:BaseUnit m="1" factor="0.001"/>' in text
    assert conversion(KNOWN["mm"], KNOWN["m"]) == (0.001, 0.0)
