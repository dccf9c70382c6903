<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Kinematics" guid="{exocosim-Kinematics-0.1.0-1}" description="Forward kinematics of the exoskeleton chains (2-dof case study, 2-dof test bench, 3-dof spherical): pose, continuous orientation inputs of the ANFIS, position Jacobian" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Kinematics" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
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
    <Unit name="m/rad">
      <BaseUnit m="1" rad="-1"/>
      <DisplayUnit name="mm/rad" factor="1000.0"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ChainSelect" description="Built-in chain of the thesis">
      <Enumeration>
        <Item name="case_study" value="1" description="2-dof scapular chain, case study (Tables 2.8, 2.10; standard DH)"/>
        <Item name="test_bench" value="2" description="2-dof scapular chain, test bench (Tables 2.11, 2.12; standard DH)"/>
        <Item name="spherical" value="3" description="3-dof spherical glenohumeral chain (Tables 2.13, 2.14; modified DH)"/>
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
  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="q1" valueReference="1" description="Joint angle 1 (theta1)" causality="input" variability="continuous">
      <Real unit="rad" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q2" valueReference="2" description="Joint angle 2 (theta2)" causality="input" variability="continuous">
      <Real unit="rad" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="q3" valueReference="3" description="Joint angle 3 (theta3); unused on 2-dof chains" causality="input" variability="continuous">
      <Real unit="rad" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="x" valueReference="10" description="End-effector position x in the base frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y" valueReference="11" description="End-effector position y in the base frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="z" valueReference="12" description="End-effector position z in the base frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="roll" valueReference="13" description="ZYX roll phi (about z), R = Rz(roll) Ry(pitch) Rx(yaw), in (-pi, pi]" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="pitch" valueReference="14" description="ZYX pitch theta (about y), in [-pi/2, pi/2]" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="yaw" valueReference="15" description="ZYX yaw psi (about x), in (-pi, pi]; 0 at gimbal lock" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="r12" valueReference="16" description="End-effector y axis, x component (rotation matrix entry r12): continuous ANFIS input" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="r22" valueReference="17" description="End-effector y axis, y component (r22): continuous ANFIS input" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="r32" valueReference="18" description="End-effector y axis, z component (r32): continuous ANFIS input" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="J11" valueReference="20" description="Position Jacobian dx/dq1 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous">
      <Real unit="m/rad"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="J12" valueReference="21" description="Position Jacobian dx/dq2 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous">
      <Real unit="m/rad"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="J21" valueReference="22" description="Position Jacobian dy/dq1 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous">
      <Real unit="m/rad"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="J22" valueReference="23" description="Position Jacobian dy/dq2 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous">
      <Real unit="m/rad"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="J31" valueReference="24" description="Position Jacobian dz/dq1 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous">
      <Real unit="m/rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="J32" valueReference="25" description="Position Jacobian dz/dq2 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous">
      <Real unit="m/rad"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="chain" valueReference="100" description="Built-in chain; ignored when chain_file is set" causality="parameter" variability="fixed">
      <Enumeration declaredType="ChainSelect" start="3"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="chain_file" valueReference="101" description="TOML/JSON chain file (kinematics crate format, mm/deg by default); absolute, or relative to the FMU&apos;s resources/; empty: use `chain`" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="2 3 4"/>
      <Unknown index="6" dependencies="2 3 4"/>
      <Unknown index="7" dependencies="2 3 4"/>
      <Unknown index="8" dependencies="2 3 4"/>
      <Unknown index="9" dependencies="2 3 4"/>
      <Unknown index="10" dependencies="2 3 4"/>
      <Unknown index="11" dependencies="2 3 4"/>
      <Unknown index="12" dependencies="2 3 4"/>
      <Unknown index="13" dependencies="2 3 4"/>
      <Unknown index="14" dependencies="2 3"/>
      <Unknown index="15" dependencies="2 3"/>
      <Unknown index="16" dependencies="2 3"/>
      <Unknown index="17" dependencies="2 3"/>
      <Unknown index="18" dependencies="2 3"/>
      <Unknown index="19" dependencies="2 3"/>
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
