"""validate(): schema layer, semantic layer, portability checks, archives.

Reference: the SSP 1.0 XSDs shipped with fmpy, and the measured limits of
libcosim and fmpy's simulate_ssp described in :mod:`shockfmu.ssp.write`.
"""

import doctest
import importlib
import zipfile

import pytest
from test_ssp_support import absorber_fmus, line_of, source_fmu, write_base  # noqa: F401

from shockfmu.ssp import read_ssd, validate
from shockfmu.ssp.validate import schema_dir


@pytest.fixture
def fmus(source_fmu, absorber_fmus):
    return source_fmu, absorber_fmus["mmr"]


def messages(problems):
    return [p.message for p in problems]


def test_schemas_are_found():
    d = schema_dir()
    assert d is not None and (d / "SystemStructureDescription.xsd").is_file()


def test_baseline_is_valid(tmp_path, fmus):
    assert validate(write_base(tmp_path, *fmus)) == []


def test_schema_only_problem_has_its_line(tmp_path, fmus):
    """Element order is a schema rule the reader does not need: only the XSD layer sees it."""
    units = ('  <ssd:Units>\n    <ssc:Unit name="N"><ssc:BaseUnit kg="1" m="1" s="-2"/>'
             '</ssc:Unit>\n  </ssd:Units>\n')
    ssd = write_base(tmp_path, *fmus, ssd_edit=[
        ('  <ssd:System name="base">', units + '  <ssd:System name="base">')])
    problems = validate(ssd)
    assert problems and all("schema SystemStructureDescription.xsd" in m
                            for m in messages(problems))
    assert problems[0].line == line_of(ssd, "<ssd:Units>")


def test_schema_and_semantic_problems_together(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<ssd:Connector name="F" kind="output">', '<ssd:Connector name="F" kind="out">'))
    line = line_of(ssd, 'kind="out"')
    problems = [p for p in validate(ssd) if p.line == line]
    assert any("schema" in p.message and "kind" in p.message for p in problems)
    assert any("kind='out' must be one of" in p.message for p in problems)


def test_inline_parameter_set_checked_against_the_ssv_schema(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<ssv:Parameter name="frequency"><ssv:Real value="3.0"/></ssv:Parameter>',
        '<ssv:Parameter name="frequency"><ssv:Real valu="3.0"/></ssv:Parameter>'))
    line = line_of(ssd, 'valu="3.0"')
    problems = validate(ssd)
    assert any(p.line == line and "SystemStructureParameterValues.xsd" in p.message
               for p in problems)
    assert any(p.line == line and "without a value" in p.message for p in problems)


def test_ssv_file_validation(tmp_path):
    p = tmp_path / "x.ssv"
    p.write_text('<?xml version="1.0"?>\n<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/'
                 'SSP1/SystemStructureParameterValues" version="1.0" name="x">\n'
                 '<ssv:Parameters>\n<ssv:Parameter name="a"><ssv:Real value="1,5"/>'
                 '</ssv:Parameter>\n</ssv:Parameters>\n</ssv:ParameterSet>\n')
    problems = validate(p)
    assert {q.line for q in problems} == {4}
    assert any("'1,5'" in m and "xs:double" in m for m in messages(problems))


# --------------------------------------------------------------- portability
def test_other_prefixes_are_valid_ssp_but_not_portable(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus)
    text = ssd.read_text().replace("ssd:", "d:").replace("xmlns:ssd=", "xmlns:d=")
    ssd.write_text(text)
    assert validate(ssd) == []
    assert read_ssd(ssd).component("abs").connectors
    port = [p for p in validate(ssd, portable=True) if "prefix" in p.message]
    assert len(port) == 1 and "'ssd:'" in port[0].message and port[0].line == 2


def test_missing_step_size_is_not_portable(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<osp:FixedStepAlgorithm baseStepSize="0.001"/>', ''))
    assert validate(ssd) == []
    assert read_ssd(ssd).step_size is None
    assert any("libcosim cannot run the file without a step size" in m
               for m in messages(validate(ssd, portable=True)))


def test_fixed_step_master_gives_the_step_but_libcosim_needs_the_algorithm(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<osp:FixedStepAlgorithm baseStepSize="0.001"/>',
        '<osp:FixedStepMaster description="x" stepSize="0.002"/>'))
    assert read_ssd(ssd).step_size == 0.002
    assert any("no osp:FixedStepAlgorithm" in m for m in messages(validate(ssd, portable=True)))


def test_untyped_connector_takes_the_fmu_type_but_is_not_portable(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<ssd:Connector name="F" kind="output"><ssc:Real unit="N"/></ssd:Connector>',
        '<ssd:Connector name="F" kind="output"/>'))
    k = read_ssd(ssd).component("abs").connectors[-1]
    assert (k.name, k.type, k.unit) == ("F", "Real", "N")
    assert any("has no type element" in m for m in messages(validate(ssd, portable=True)))


def test_unconnected_input_is_not_portable(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<ssd:Connector name="F" kind="output">',
        '<ssd:Connector name="R_jounce" kind="input"><ssc:Real unit="ohm"/></ssd:Connector>'
        '<ssd:Connector name="F" kind="output">'))
    assert validate(ssd) == []
    assert any("R_jounce is not connected" in m for m in messages(validate(ssd, portable=True)))


def test_unit_conversion_without_transformation_is_not_portable(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus)
    hits = [p for p in validate(ssd, portable=True) if "conversion mm -> m is lost" in p.message]
    assert [p.line for p in hits] == [line_of(ssd, 'endConnector="x"')]


# --------------------------------------------------------------------- archives
def test_problems_inside_an_archive_name_the_member(tmp_path, fmus):
    ssd = write_base(tmp_path, *fmus, ssd_edit=(
        '<ssd:Connector name="F" kind="output">', '<ssd:Connector name="Force" kind="output">'))
    ssp = tmp_path / "x.ssp"
    text = ssd.read_text().replace(f'source="{fmus[0]}"', 'source="resources/src.fmu"')
    text = text.replace(f'source="{fmus[1]}"', 'source="resources/mmr.fmu"')
    with zipfile.ZipFile(ssp, "w") as z:
        z.writestr("SystemStructure.ssd", text)
        z.write(tmp_path / "src.ssv", "src.ssv")
        z.write(fmus[0], "resources/src.fmu")
        z.write(fmus[1], "resources/mmr.fmu")
    problems = validate(ssp)
    assert [(p.file, "Force" in p.message) for p in problems] == [
        (f"{ssp}!SystemStructure.ssd", True)]


# --------------------------------------------------------------------- doctests
@pytest.mark.parametrize("module", ["_xml", "units", "ssv", "ssd", "write", "validate"])
def test_docstring_examples_run(module):
    mod = importlib.import_module(f"shockfmu.ssp.{module}")
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
