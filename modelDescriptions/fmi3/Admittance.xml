<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Admittance" instantiationToken="{exocosim-Admittance-0.1.0-1}" description="Joint-space admittance control: user torque from the spring, exact 1/(J s^2 + beta s + K) filter, +-20 deg and stop clamps" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Admittance" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="mN.m" factor="1000.0"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
      <DisplayUnit name="g.cm2" factor="10000000.0"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="AdmittancePreset" description="Admittance presets of thesis section 3.4">
      <Item name="viscous" value="1" description="K = 0, beta = 20, 20, 20 N.m.s/rad"/>
      <Item name="viscous_elastic" value="2" description="beta = 15, 15, 10 N.m.s/rad, K = 10, 15, 16 N.m/rad"/>
    </EnumerationType>
    <EnumerationType name="StructureCompensation" description="What is subtracted from K_spring * delta to get the user torque">
      <Item name="offset" value="1" description="constant structure_torque_offset_i (thesis)"/>
      <Item name="gravity_model" value="2" description="g(q) of the chain with the ArmDynamics defaults and tip_mass"/>
    </EnumerationType>
    <EnumerationType name="ChainSelect" description="Built-in exoskeleton chain (thesis Tables 2.8-2.14)">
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
    <Float64 name="theta_ik_1" valueReference="1" description="Inverse-kinematics target of joint 1" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="sensed_deflection_1" valueReference="4" description="Spring.sensed_deflection of joint 1 (gear - link)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="q_1" valueReference="7" description="Joint 1 angle for the gravity model (unused with offsets)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="theta_ctrl_1" valueReference="10" description="Control target theta_ik + theta_dyn of joint 1, inside the stops" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="theta_ctrl_increments_1" valueReference="13" description="theta_ctrl_1 in drive increments from the lower stop" causality="output" variability="discrete"/>
    <Float64 name="theta_dyn_1" valueReference="16" description="Admittance displacement of joint 1 (clamped)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="user_torque_1" valueReference="19" description="User torque estimate of joint 1: structure torque - K_spring * delta" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="structure_torque_1" valueReference="25" description="Structure torque subtracted on joint 1 (offset or g(q))" causality="output" variability="continuous" unit="N.m"/>
    <Boolean name="clamped_1" valueReference="22" description="theta_dyn or theta_ctrl of joint 1 is at a limit" causality="output" variability="discrete"/>
    <Float64 name="inertia_1" valueReference="116" description="Virtual inertia J of joint 1 (default 0.2; 0 = first order)" causality="parameter" variability="tunable" unit="kg.m2" start="0.2"/>
    <Float64 name="damping_1" valueReference="110" description="Damping beta of joint 1 (preset unless set)" causality="parameter" variability="tunable" unit="N.m.s/rad" start="15.0"/>
    <Float64 name="stiffness_1" valueReference="113" description="Stiffness K of joint 1 (preset unless set; 0 = viscous)" causality="parameter" variability="tunable" unit="N.m/rad" start="10.0"/>
    <Float64 name="spring_stiffness_1" valueReference="120" description="K_spring of joint 1 for tau = K * delta (the Spring&apos;s configured_stiffness)" causality="parameter" variability="fixed" unit="N.m/rad" start="988.0"/>
    <Float64 name="structure_torque_offset_1" valueReference="123" description="Constant structure torque of joint 1 (structure_compensation = offset)" causality="parameter" variability="tunable" unit="N.m" start="0.0"/>
    <Float64 name="theta_ik_2" valueReference="2" description="Inverse-kinematics target of joint 2" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="sensed_deflection_2" valueReference="5" description="Spring.sensed_deflection of joint 2 (gear - link)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="q_2" valueReference="8" description="Joint 2 angle for the gravity model (unused with offsets)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="theta_ctrl_2" valueReference="11" description="Control target theta_ik + theta_dyn of joint 2, inside the stops" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="theta_ctrl_increments_2" valueReference="14" description="theta_ctrl_2 in drive increments from the lower stop" causality="output" variability="discrete"/>
    <Float64 name="theta_dyn_2" valueReference="17" description="Admittance displacement of joint 2 (clamped)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="user_torque_2" valueReference="20" description="User torque estimate of joint 2: structure torque - K_spring * delta" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="structure_torque_2" valueReference="26" description="Structure torque subtracted on joint 2 (offset or g(q))" causality="output" variability="continuous" unit="N.m"/>
    <Boolean name="clamped_2" valueReference="23" description="theta_dyn or theta_ctrl of joint 2 is at a limit" causality="output" variability="discrete"/>
    <Float64 name="inertia_2" valueReference="117" description="Virtual inertia J of joint 2 (default 0.2; 0 = first order)" causality="parameter" variability="tunable" unit="kg.m2" start="0.2"/>
    <Float64 name="damping_2" valueReference="111" description="Damping beta of joint 2 (preset unless set)" causality="parameter" variability="tunable" unit="N.m.s/rad" start="15.0"/>
    <Float64 name="stiffness_2" valueReference="114" description="Stiffness K of joint 2 (preset unless set; 0 = viscous)" causality="parameter" variability="tunable" unit="N.m/rad" start="15.0"/>
    <Float64 name="spring_stiffness_2" valueReference="121" description="K_spring of joint 2 for tau = K * delta (the Spring&apos;s configured_stiffness)" causality="parameter" variability="fixed" unit="N.m/rad" start="988.0"/>
    <Float64 name="structure_torque_offset_2" valueReference="124" description="Constant structure torque of joint 2 (structure_compensation = offset)" causality="parameter" variability="tunable" unit="N.m" start="0.0"/>
    <Float64 name="theta_ik_3" valueReference="3" description="Inverse-kinematics target of joint 3" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="sensed_deflection_3" valueReference="6" description="Spring.sensed_deflection of joint 3 (gear - link)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="q_3" valueReference="9" description="Joint 3 angle for the gravity model (unused with offsets)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="theta_ctrl_3" valueReference="12" description="Control target theta_ik + theta_dyn of joint 3, inside the stops" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="theta_ctrl_increments_3" valueReference="15" description="theta_ctrl_3 in drive increments from the lower stop" causality="output" variability="discrete"/>
    <Float64 name="theta_dyn_3" valueReference="18" description="Admittance displacement of joint 3 (clamped)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="user_torque_3" valueReference="21" description="User torque estimate of joint 3: structure torque - K_spring * delta" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="structure_torque_3" valueReference="27" description="Structure torque subtracted on joint 3 (offset or g(q))" causality="output" variability="continuous" unit="N.m"/>
    <Boolean name="clamped_3" valueReference="24" description="theta_dyn or theta_ctrl of joint 3 is at a limit" causality="output" variability="discrete"/>
    <Float64 name="inertia_3" valueReference="118" description="Virtual inertia J of joint 3 (default 0.2; 0 = first order)" causality="parameter" variability="tunable" unit="kg.m2" start="0.2"/>
    <Float64 name="damping_3" valueReference="112" description="Damping beta of joint 3 (preset unless set)" causality="parameter" variability="tunable" unit="N.m.s/rad" start="10.0"/>
    <Float64 name="stiffness_3" valueReference="115" description="Stiffness K of joint 3 (preset unless set; 0 = viscous)" causality="parameter" variability="tunable" unit="N.m/rad" start="16.0"/>
    <Float64 name="spring_stiffness_3" valueReference="122" description="K_spring of joint 3 for tau = K * delta (the Spring&apos;s configured_stiffness)" causality="parameter" variability="fixed" unit="N.m/rad" start="988.0"/>
    <Float64 name="structure_torque_offset_3" valueReference="125" description="Constant structure torque of joint 3 (structure_compensation = offset)" causality="parameter" variability="tunable" unit="N.m" start="0.0"/>
    <Enumeration name="preset" valueReference="100" description="Admittance preset; damping/stiffness/inertia not set explicitly come from it" causality="parameter" variability="fixed" declaredType="AdmittancePreset" start="2"/>
    <Enumeration name="structure_compensation" valueReference="101" description="Subtract a constant offset or the gravity model g(q)" causality="parameter" variability="fixed" declaredType="StructureCompensation" start="1"/>
    <Enumeration name="chain" valueReference="102" description="Chain: mechanical stops and gravity model" causality="parameter" variability="fixed" declaredType="ChainSelect" start="3"/>
    <Float64 name="theta_dyn_limit" valueReference="103" description="Limit of |theta_dyn| (thesis: 20 deg)" causality="parameter" variability="fixed" unit="rad" start="0.3490658503988659"/>
    <Float64 name="increments_per_revolution" valueReference="104" description="Drive increments per output revolution (EC45 819200, EC90 2560000)" causality="parameter" variability="fixed" start="819200.0"/>
    <Float64 name="tip_mass" valueReference="105" description="Load at the end-effector in the gravity model (thesis: 3 kg)" causality="parameter" variability="fixed" unit="kg" start="3.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="1"/>
    <Output valueReference="13" dependencies="1"/>
    <Output valueReference="16" dependencies="1"/>
    <Output valueReference="19" dependencies="4 7"/>
    <Output valueReference="25" dependencies="7"/>
    <Output valueReference="22" dependencies="1"/>
    <Output valueReference="11" dependencies="2"/>
    <Output valueReference="14" dependencies="2"/>
    <Output valueReference="17" dependencies="2"/>
    <Output valueReference="20" dependencies="5 8"/>
    <Output valueReference="26" dependencies="8"/>
    <Output valueReference="23" dependencies="2"/>
    <Output valueReference="12" dependencies="3"/>
    <Output valueReference="15" dependencies="3"/>
    <Output valueReference="18" dependencies="3"/>
    <Output valueReference="21" dependencies="6 9"/>
    <Output valueReference="27" dependencies="9"/>
    <Output valueReference="24" dependencies="3"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="26"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="18"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="27"/>
    <InitialUnknown valueReference="24"/>
  </ModelStructure>
</fmiModelDescription>
