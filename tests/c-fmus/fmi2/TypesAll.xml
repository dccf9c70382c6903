<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TypesAll" guid="{exocosim-TypesAll-fmi2-0001}"
  description="One input and one output of every FMI 2.0 type (exocosim test FMU)"
  generationTool="exocosim tests/c-fmus" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TypesAll" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Speed"><Real quantity="Velocity" unit="m/s" nominal="10"/></SimpleType>
    <SimpleType name="Color">
      <Enumeration>
        <Item name="red" value="1"/><Item name="green" value="2"/><Item name="blue" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logAll"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <VendorAnnotations><Tool name="exocosim"><anything goes="here"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="r_in" valueReference="0" causality="input" variability="continuous">
      <Real declaredType="Speed" start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="r_out" valueReference="1" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Speed"/>
    </ScalarVariable>
    <ScalarVariable name="i_in" valueReference="2" causality="input" variability="discrete">
      <Integer start="7"/>
    </ScalarVariable>
    <ScalarVariable name="i_out" valueReference="3" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="b_in" valueReference="4" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="b_out" valueReference="5" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="s_in" valueReference="6" causality="input" variability="discrete">
      <String start="abc"/>
    </ScalarVariable>
    <ScalarVariable name="s_out" valueReference="7" causality="output" variability="discrete">
      <String/>
    </ScalarVariable>
    <ScalarVariable name="e_in" valueReference="8" causality="input" variability="discrete">
      <Enumeration declaredType="Color" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="e_out" valueReference="9" causality="output" variability="discrete">
      <Enumeration declaredType="Color"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1" dependenciesKind="fixed"/>
      <Unknown index="4" dependencies="3"/>
      <Unknown index="6" dependencies="5"/>
      <Unknown index="8" dependencies="7"/>
      <Unknown index="10" dependencies="9"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1"/>
      <Unknown index="4" dependencies="3"/>
      <Unknown index="6" dependencies="5"/>
      <Unknown index="8" dependencies="7"/>
      <Unknown index="10" dependencies="9"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
