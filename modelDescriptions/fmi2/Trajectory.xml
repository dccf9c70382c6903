<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Trajectory" guid="{exocosim-Trajectory-0.1.0-1}" description="Exercise path player: joint angles and poses from CSV, linear or monotone cubic, holding at the end" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Trajectory" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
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
    <SimpleType name="PathSelect" description="Which path to play">
      <Enumeration>
        <Item name="abduction" value="1" description="3-dof shoulder abduction test path (10 s, shipped)"/>
        <Item name="flexion" value="2" description="3-dof shoulder flexion test path (10 s, shipped)"/>
        <Item name="file" value="3" description="the CSV named by path_file"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Interpolation" description="Interpolation between CSV rows">
      <Enumeration>
        <Item name="linear" value="1" description="piecewise linear"/>
        <Item name="cubic" value="2" description="monotone cubic Hermite (C1, no overshoot)"/>
      </Enumeration>
    </SimpleType>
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
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="q1" valueReference="1" description="Joint 1 angle of the path" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q2" valueReference="2" description="Joint 2 angle of the path" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="q3" valueReference="3" description="Joint 3 angle of the path" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="x" valueReference="4" description="End-effector x of the path" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y" valueReference="5" description="End-effector y of the path" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="z" valueReference="6" description="End-effector z of the path" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="roll" valueReference="7" description="ZYX roll of the path" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="pitch" valueReference="8" description="ZYX pitch of the path" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="yaw" valueReference="9" description="ZYX yaw of the path" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="r12" valueReference="10" description="End-effector y axis, x component (r12)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="r22" valueReference="11" description="End-effector y axis, y component (r22)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="r32" valueReference="12" description="End-effector y axis, z component (r32)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="path_time" valueReference="20" description="Time within the path" causality="output" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="finished" valueReference="21" description="Past the path&apos;s last row (holding its last sample)" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="path" valueReference="100" description="Shipped path or file" causality="parameter" variability="fixed">
      <Enumeration declaredType="PathSelect" start="1"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="path_file" valueReference="101" description="CSV path file (path = file): absolute, or relative to resources/" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="interpolation" valueReference="102" description="Interpolation between rows" causality="parameter" variability="fixed">
      <Enumeration declaredType="Interpolation" start="2"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="start_time" valueReference="103" description="Simulation time at which the path&apos;s t = 0 is played" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
