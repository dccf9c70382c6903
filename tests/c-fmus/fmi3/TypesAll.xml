<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="TypesAll" instantiationToken="{exocosim-TypesAll-fmi3-0001}"
  description="One input and one output of every FMI 3.0 type (exocosim test FMU)"
  generationTool="exocosim tests/c-fmus" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="TypesAll" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="false"/>
  <UnitDefinitions>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="km/h" factor="3.6"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Speed" quantity="Velocity" unit="m/s" nominal="10"/>
    <EnumerationType name="Color">
      <Item name="red" value="1"/><Item name="green" value="2"/><Item name="blue" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logAll"/>
    <Category name="logStatusError"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000" causality="independent" variability="continuous" description="simulation time"/>
    <Float32 name="f32_in" valueReference="0" causality="input" variability="continuous" unit="m/s" start="0.25"/>
    <Float32 name="f32_out" valueReference="1" causality="output" variability="continuous" unit="m/s"/>
    <Float64 name="f64_in" valueReference="2" causality="input" variability="continuous" declaredType="Speed" start="0.5"/>
    <Float64 name="f64_out" valueReference="3" causality="output" variability="continuous" declaredType="Speed"/>
    <Int8 name="i8_in" valueReference="4" causality="input" variability="discrete" start="1"/>
    <Int8 name="i8_out" valueReference="5" causality="output" variability="discrete"/>
    <UInt8 name="u8_in" valueReference="6" causality="input" variability="discrete" start="2"/>
    <UInt8 name="u8_out" valueReference="7" causality="output" variability="discrete"/>
    <Int16 name="i16_in" valueReference="8" causality="input" variability="discrete" start="3"/>
    <Int16 name="i16_out" valueReference="9" causality="output" variability="discrete"/>
    <UInt16 name="u16_in" valueReference="10" causality="input" variability="discrete" start="4"/>
    <UInt16 name="u16_out" valueReference="11" causality="output" variability="discrete"/>
    <Int32 name="i32_in" valueReference="12" causality="input" variability="discrete" start="5"/>
    <Int32 name="i32_out" valueReference="13" causality="output" variability="discrete"/>
    <UInt32 name="u32_in" valueReference="14" causality="input" variability="discrete" start="6"/>
    <UInt32 name="u32_out" valueReference="15" causality="output" variability="discrete"/>
    <Int64 name="i64_in" valueReference="16" causality="input" variability="discrete" start="7"/>
    <Int64 name="i64_out" valueReference="17" causality="output" variability="discrete"/>
    <UInt64 name="u64_in" valueReference="18" causality="input" variability="discrete" start="8"/>
    <UInt64 name="u64_out" valueReference="19" causality="output" variability="discrete"/>
    <Boolean name="b_in" valueReference="20" causality="input" variability="discrete" start="false"/>
    <Boolean name="b_out" valueReference="21" causality="output" variability="discrete"/>
    <String name="s_in" valueReference="22" causality="input" variability="discrete"><Start value="abc"/></String>
    <String name="s_out" valueReference="23" causality="output" variability="discrete"/>
    <Binary name="bin_in" valueReference="24" causality="input" variability="discrete"><Start value="0102ff"/></Binary>
    <Binary name="bin_out" valueReference="25" causality="output" variability="discrete"/>
    <Enumeration name="e_in" valueReference="26" causality="input" variability="discrete" declaredType="Color" start="1"/>
    <Enumeration name="e_out" valueReference="27" causality="output" variability="discrete" declaredType="Color"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="0" dependenciesKind="dependent"/>
    <Output valueReference="3" dependencies="2" dependenciesKind="dependent"/>
    <Output valueReference="5" dependencies="4" dependenciesKind="dependent"/>
    <Output valueReference="7" dependencies="6" dependenciesKind="dependent"/>
    <Output valueReference="9" dependencies="8" dependenciesKind="dependent"/>
    <Output valueReference="11" dependencies="10" dependenciesKind="dependent"/>
    <Output valueReference="13" dependencies="12" dependenciesKind="dependent"/>
    <Output valueReference="15" dependencies="14" dependenciesKind="dependent"/>
    <Output valueReference="17" dependencies="16" dependenciesKind="dependent"/>
    <Output valueReference="19" dependencies="18" dependenciesKind="dependent"/>
    <Output valueReference="21" dependencies="20" dependenciesKind="dependent"/>
    <Output valueReference="23" dependencies="22" dependenciesKind="dependent"/>
    <Output valueReference="25" dependencies="24" dependenciesKind="dependent"/>
    <Output valueReference="27" dependencies="26" dependenciesKind="dependent"/>
  </ModelStructure>
</fmiModelDescription>
