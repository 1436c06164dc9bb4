<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="quarter_car_c"
  guid="{8c4a2f0e-5b1d-4e7a-9c3f-2d6b8a1e4f70}"
  description="Two-degree-of-freedom quarter car with tire lift-off (absorber force as input), written in C"
  generationTool="shockfmu"
  version="0.1.0"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="quarter_car_c"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="quarter_car.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="Errors: inadmissible values, numerical failure"/>
    <Category name="logAll" description="Everything else"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="m_s" valueReference="0" description="Sprung mass of the corner" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="250.0" min="0.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="m_u" valueReference="1" description="Unsprung mass (wheel, tire, brake, share of the links)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="37.5" min="0.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="k_s" valueReference="2" description="Suspension spring rate at the wheel" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="15825.0" min="0.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="c_s" valueReference="3" description="Internal passive damper (0: the absorber unit supplies damping)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="k_t" valueReference="4" description="Tire vertical stiffness" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="163250.0" min="0.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="c_t" valueReference="5" description="Tire vertical damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="0.0" min="0.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="z_s0" valueReference="6" description="Initial sprung displacement from static equilibrium" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="z_u0" valueReference="7" description="Initial unsprung displacement from static equilibrium" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="h_max" valueReference="8" description="Longest internal substep (longer communication steps are split)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.001" min="0.0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="z_r" valueReference="9" description="Road height under the tire" causality="input" variability="continuous">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="dz_r" valueReference="10" description="Rate of the road height under the tire" causality="input" variability="continuous">
      <Real unit="m/s" start="0.0" derivative="10"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="F" valueReference="11" description="Absorber force: down on the body, up on the wheel when positive" causality="input" variability="continuous">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="x" valueReference="12" description="Absorber extension from the static position (z_s - z_u)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="v" valueReference="13" description="Rate of extension of the absorber" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="a_s" valueReference="14" description="Vertical acceleration of the sprung mass" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="F_tire_dyn" valueReference="15" description="Dynamic tire force (total minus static; &gt;= -static load)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="travel" valueReference="16" description="Suspension travel from static (equal to x)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="z_s" valueReference="17" description="Sprung displacement from static equilibrium" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="z_u" valueReference="18" description="Unsprung displacement from static equilibrium" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="dz_s" valueReference="19" description="Vertical velocity of the sprung mass (for skyhook control)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies="12"/>
      <Unknown index="16" dependencies="10 11"/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
