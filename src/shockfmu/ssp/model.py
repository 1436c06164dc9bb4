"""In-memory form of an SSP system: what the SSP reader produces and the master consumes.

The reader (:mod:`shockfmu.ssp.ssd`) resolves every path, parameter binding,
unit and transformation, so the master works on plain data: FMU files,
start values by variable name, and connections with an affine map
``end = factor * start + offset`` (unit conversion folded in).
"""

from dataclasses import dataclass, field


@dataclass
class Connector:
    """A connector of a component (an FMU variable) as declared in the SSD."""

    name: str
    kind: str  # "input", "output", "parameter", "calculatedParameter", "inout"
    type: str = "Real"  # "Real", "Integer", "Boolean", "String"
    unit: str | None = None


@dataclass
class Component:
    """One FMU instance of the system."""

    name: str
    source: str  # absolute path of the .fmu file (extracted from an .ssp when needed)
    connectors: list = field(default_factory=list)  # list of Connector
    parameters: dict = field(default_factory=dict)  # variable name -> value (float/int/bool/str)
    # .ssv files bound to this component, in binding order (absolute paths); their values
    # are already in ``parameters`` (the writer references them instead of inlining).
    parameter_sources: list = field(default_factory=list)


@dataclass
class Connection:
    """``end = factor * start + offset``; unit conversion and LinearTransformation folded in."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class System:
    """A flat co-simulation system (one level, as libcosim requires)."""

    name: str
    components: list = field(default_factory=list)  # list of Component
    connections: list = field(default_factory=list)  # list of Connection
    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None  # from osp:FixedStepAlgorithm / DefaultExperiment annotation
    source_file: str | None = None
    # unit name -> shockfmu.ssp.units.UnitDef, from ssd:Units and the FMUs' UnitDefinitions
    units: dict = field(default_factory=dict)
    # the description attribute of ssd:SystemStructureDescription (free text)
    description: str = ""

    def component(self, name):
        """The component called ``name`` (KeyError if absent).

        Parameters
        ----------
        name : str
            Component name.

        Returns
        -------
        Component
            The component.
        """
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)
