"""Units a system file declares, as the master's connections convert them."""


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
