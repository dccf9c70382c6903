<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Trajectory" instantiationToken="{exocosim-Trajectory-0.1.0-1}" description="Exercise path player: joint angles and poses from CSV, linear or monotone cubic, holding at the end" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Trajectory" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000.0"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="PathSelect" description="Which path to play">
      <Item name="abduction" value="1" description="3-dof shoulder abduction test path (10 s, shipped)"/>
      <Item name="flexion" value="2" description="3-dof shoulder flexion test path (10 s, shipped)"/>
      <Item name="file" value="3" description="the CSV named by path_file"/>
    </EnumerationType>
    <EnumerationType name="Interpolation" description="Interpolation between CSV rows">
      <Item name="linear" value="1" description="piecewise linear"/>
      <Item name="cubic" value="2" description="monotone cubic Hermite (C1, no overshoot)"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events (mode changes, warnings raised by the model)"/>
    <Category name="logStatusWarning" description="Calls that return a warning"/>
    <Category name="logStatusDiscard" description="Calls that return discard"/>
    <Category name="logStatusError" description="Calls that return an error"/>
    <Category name="logStatusFatal" description="Calls that return fatal"/>
    <Category name="logCalls" description="Every FMI function call"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="q1" valueReference="1" description="Joint 1 angle of the path" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="q2" valueReference="2" description="Joint 2 angle of the path" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="q3" valueReference="3" description="Joint 3 angle of the path" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="x" valueReference="4" description="End-effector x of the path" causality="output" variability="continuous" unit="m"/>
    <Float64 name="y" valueReference="5" description="End-effector y of the path" causality="output" variability="continuous" unit="m"/>
    <Float64 name="z" valueReference="6" description="End-effector z of the path" causality="output" variability="continuous" unit="m"/>
    <Float64 name="roll" valueReference="7" description="ZYX roll of the path" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="pitch" valueReference="8" description="ZYX pitch of the path" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="yaw" valueReference="9" description="ZYX yaw of the path" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="r12" valueReference="10" description="End-effector y axis, x component (r12)" causality="output" variability="continuous"/>
    <Float64 name="r22" valueReference="11" description="End-effector y axis, y component (r22)" causality="output" variability="continuous"/>
    <Float64 name="r32" valueReference="12" description="End-effector y axis, z component (r32)" causality="output" variability="continuous"/>
    <Float64 name="path_time" valueReference="20" description="Time within the path" causality="output" variability="continuous" unit="s"/>
    <Boolean name="finished" valueReference="21" description="Past the path&apos;s last row (holding its last sample)" causality="output" variability="discrete"/>
    <Enumeration name="path" valueReference="100" description="Shipped path or file" causality="parameter" variability="fixed" declaredType="PathSelect" start="1"/>
    <String name="path_file" valueReference="101" description="CSV path file (path = file): absolute, or relative to resources/" causality="parameter" variability="fixed">
      <Start value=""/>
    </String>
    <Enumeration name="interpolation" valueReference="102" description="Interpolation between rows" causality="parameter" variability="fixed" declaredType="Interpolation" start="2"/>
    <Float64 name="start_time" valueReference="103" description="Simulation time at which the path&apos;s t = 0 is played" causality="parameter" variability="fixed" unit="s" start="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <Output valueReference="21" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
  </ModelStructure>
</fmiModelDescription>
