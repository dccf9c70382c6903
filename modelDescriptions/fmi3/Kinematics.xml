<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Kinematics" instantiationToken="{exocosim-Kinematics-0.1.0-1}" description="Forward kinematics of the exoskeleton chains (2-dof case study, 2-dof test bench, 3-dof spherical): pose, continuous orientation inputs of the ANFIS, position Jacobian" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Kinematics" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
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
    <EnumerationType name="ChainSelect" description="Built-in chain of the thesis">
      <Item name="case_study" value="1" description="2-dof scapular chain, case study (Tables 2.8, 2.10; standard DH)"/>
      <Item name="test_bench" value="2" description="2-dof scapular chain, test bench (Tables 2.11, 2.12; standard DH)"/>
      <Item name="spherical" value="3" description="3-dof spherical glenohumeral chain (Tables 2.13, 2.14; modified DH)"/>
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
  <DefaultExperiment startTime="0.0" stopTime="1.0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="q1" valueReference="1" description="Joint angle 1 (theta1)" causality="input" variability="continuous" unit="rad" min="-1000.0" max="1000.0" start="0.0"/>
    <Float64 name="q2" valueReference="2" description="Joint angle 2 (theta2)" causality="input" variability="continuous" unit="rad" min="-1000.0" max="1000.0" start="0.0"/>
    <Float64 name="q3" valueReference="3" description="Joint angle 3 (theta3); unused on 2-dof chains" causality="input" variability="continuous" unit="rad" min="-1000.0" max="1000.0" start="0.0"/>
    <Float64 name="x" valueReference="10" description="End-effector position x in the base frame" causality="output" variability="continuous" unit="m"/>
    <Float64 name="y" valueReference="11" description="End-effector position y in the base frame" causality="output" variability="continuous" unit="m"/>
    <Float64 name="z" valueReference="12" description="End-effector position z in the base frame" causality="output" variability="continuous" unit="m"/>
    <Float64 name="roll" valueReference="13" description="ZYX roll phi (about z), R = Rz(roll) Ry(pitch) Rx(yaw), in (-pi, pi]" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="pitch" valueReference="14" description="ZYX pitch theta (about y), in [-pi/2, pi/2]" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="yaw" valueReference="15" description="ZYX yaw psi (about x), in (-pi, pi]; 0 at gimbal lock" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="r12" valueReference="16" description="End-effector y axis, x component (rotation matrix entry r12): continuous ANFIS input" causality="output" variability="continuous"/>
    <Float64 name="r22" valueReference="17" description="End-effector y axis, y component (r22): continuous ANFIS input" causality="output" variability="continuous"/>
    <Float64 name="r32" valueReference="18" description="End-effector y axis, z component (r32): continuous ANFIS input" causality="output" variability="continuous"/>
    <Float64 name="J11" valueReference="20" description="Position Jacobian dx/dq1 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous" unit="m/rad"/>
    <Float64 name="J12" valueReference="21" description="Position Jacobian dx/dq2 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous" unit="m/rad"/>
    <Float64 name="J21" valueReference="22" description="Position Jacobian dy/dq1 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous" unit="m/rad"/>
    <Float64 name="J22" valueReference="23" description="Position Jacobian dy/dq2 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous" unit="m/rad"/>
    <Float64 name="J31" valueReference="24" description="Position Jacobian dz/dq1 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous" unit="m/rad"/>
    <Float64 name="J32" valueReference="25" description="Position Jacobian dz/dq2 (2-dof chains; 0 on the 3-dof chain)" causality="output" variability="continuous" unit="m/rad"/>
    <Enumeration name="chain" valueReference="100" description="Built-in chain; ignored when chain_file is set" causality="parameter" variability="fixed" declaredType="ChainSelect" start="3"/>
    <String name="chain_file" valueReference="101" description="TOML/JSON chain file (kinematics crate format, mm/deg by default); absolute, or relative to the FMU&apos;s resources/; empty: use `chain`" causality="parameter" variability="fixed">
      <Start value=""/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="1 2 3"/>
    <Output valueReference="11" dependencies="1 2 3"/>
    <Output valueReference="12" dependencies="1 2 3"/>
    <Output valueReference="13" dependencies="1 2 3"/>
    <Output valueReference="14" dependencies="1 2 3"/>
    <Output valueReference="15" dependencies="1 2 3"/>
    <Output valueReference="16" dependencies="1 2 3"/>
    <Output valueReference="17" dependencies="1 2 3"/>
    <Output valueReference="18" dependencies="1 2 3"/>
    <Output valueReference="20" dependencies="1 2"/>
    <Output valueReference="21" dependencies="1 2"/>
    <Output valueReference="22" dependencies="1 2"/>
    <Output valueReference="23" dependencies="1 2"/>
    <Output valueReference="24" dependencies="1 2"/>
    <Output valueReference="25" dependencies="1 2"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="18"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
  </ModelStructure>
</fmiModelDescription>
