<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ArmDynamics" guid="{exocosim-ArmDynamics-0.1.0-2}" description="Rigid-body dynamics of the 2-dof / 3-dof exoskeleton chains: mass matrix, Coriolis, gravity, friction, mechanical stops" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ArmDynamics" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="mN.m" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.54929658551372"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000.0"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
      <DisplayUnit name="g.cm2" factor="10000000.0"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ChainSelect" description="Built-in exoskeleton chain (thesis Tables 2.8-2.14)">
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
    <ScalarVariable name="spring_torque_1" valueReference="1" description="Spring.torque of joint 1: drives the link forward" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="interaction_torque_1" valueReference="4" description="Patient&apos;s torque on joint 1, positive forward" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="q1" valueReference="10" description="Joint 1 angle (to Spring.load_angle)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="qd1" valueReference="13" description="Joint 1 speed (to Spring.load_speed)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="gravity_torque_1" valueReference="16" description="g(q) of joint 1: torque needed to hold the arm" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="stop_torque_1" valueReference="19" description="Mechanical stop torque on joint 1" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="initial_q1" valueReference="101" description="Joint 1 angle at the start (default: middle of its range)" causality="parameter" variability="fixed">
      <Real unit="rad" start="-0.15707963267948966"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="initial_qd1" valueReference="104" description="Joint 1 speed at the start" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="friction_1" valueReference="113" description="Viscous friction of joint 1 (default 0.5, assumed)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.5"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="mass_1" valueReference="200" description="Mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.5"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="com_x_1" valueReference="201" description="Centre of mass x (body frame) of body 1" causality="parameter" variability="fixed">
      <Real unit="m" start="0.05"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="com_y_1" valueReference="202" description="Centre of mass y (body frame) of body 1" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="com_z_1" valueReference="203" description="Centre of mass z (body frame) of body 1" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="ixx_1" valueReference="204" description="Inertia xx about the centre of mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.001"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="iyy_1" valueReference="205" description="Inertia yy about the centre of mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.001"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="izz_1" valueReference="206" description="Inertia zz about the centre of mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.001"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="ixy_1" valueReference="207" description="Inertia xy about the centre of mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="ixz_1" valueReference="208" description="Inertia xz about the centre of mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="iyz_1" valueReference="209" description="Inertia yz about the centre of mass of body 1" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="spring_torque_2" valueReference="2" description="Spring.torque of joint 2: drives the link forward" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="interaction_torque_2" valueReference="5" description="Patient&apos;s torque on joint 2, positive forward" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="q2" valueReference="11" description="Joint 2 angle (to Spring.load_angle)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="qd2" valueReference="14" description="Joint 2 speed (to Spring.load_speed)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="gravity_torque_2" valueReference="17" description="g(q) of joint 2: torque needed to hold the arm" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="stop_torque_2" valueReference="20" description="Mechanical stop torque on joint 2" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="initial_q2" valueReference="102" description="Joint 2 angle at the start (default: middle of its range)" causality="parameter" variability="fixed">
      <Real unit="rad" start="1.53588974175501"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="initial_qd2" valueReference="105" description="Joint 2 speed at the start" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="friction_2" valueReference="114" description="Viscous friction of joint 2 (default 0.5, assumed)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.5"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="mass_2" valueReference="210" description="Mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg" start="0.5"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="com_x_2" valueReference="211" description="Centre of mass x (body frame) of body 2" causality="parameter" variability="fixed">
      <Real unit="m" start="0.05"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="com_y_2" valueReference="212" description="Centre of mass y (body frame) of body 2" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="com_z_2" valueReference="213" description="Centre of mass z (body frame) of body 2" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="ixx_2" valueReference="214" description="Inertia xx about the centre of mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.001"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="iyy_2" valueReference="215" description="Inertia yy about the centre of mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.001"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="izz_2" valueReference="216" description="Inertia zz about the centre of mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.001"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="ixy_2" valueReference="217" description="Inertia xy about the centre of mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="ixz_2" valueReference="218" description="Inertia xz about the centre of mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="iyz_2" valueReference="219" description="Inertia yz about the centre of mass of body 2" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="spring_torque_3" valueReference="3" description="Spring.torque of joint 3: drives the link forward" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="interaction_torque_3" valueReference="6" description="Patient&apos;s torque on joint 3, positive forward" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="q3" valueReference="12" description="Joint 3 angle (to Spring.load_angle)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="qd3" valueReference="15" description="Joint 3 speed (to Spring.load_speed)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="gravity_torque_3" valueReference="18" description="g(q) of joint 3: torque needed to hold the arm" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="stop_torque_3" valueReference="21" description="Mechanical stop torque on joint 3" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="initial_q3" valueReference="103" description="Joint 3 angle at the start (default: middle of its range)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.6981317007977319"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="initial_qd3" valueReference="106" description="Joint 3 speed at the start" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="friction_3" valueReference="115" description="Viscous friction of joint 3 (default 0.5, assumed)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.5"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="mass_3" valueReference="220" description="Mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg" start="3.0"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="com_x_3" valueReference="221" description="Centre of mass x (body frame) of body 3" causality="parameter" variability="fixed">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="com_y_3" valueReference="222" description="Centre of mass y (body frame) of body 3" causality="parameter" variability="fixed">
      <Real unit="m" start="0.22993"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="com_z_3" valueReference="223" description="Centre of mass z (body frame) of body 3" causality="parameter" variability="fixed">
      <Real unit="m" start="0.1078"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="ixx_3" valueReference="224" description="Inertia xx about the centre of mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.003000000000000001"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="iyy_3" valueReference="225" description="Inertia yy about the centre of mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.003000000000000001"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="izz_3" valueReference="226" description="Inertia zz about the centre of mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.003000000000000001"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="ixy_3" valueReference="227" description="Inertia xy about the centre of mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="ixz_3" valueReference="228" description="Inertia xz about the centre of mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="iyz_3" valueReference="229" description="Inertia yz about the centre of mass of body 3" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="gravity_x" valueReference="107" description="Gravity in the chain&apos;s base frame (default (0, 0, -9.80665): base z up)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="gravity_y" valueReference="108" description="Gravity in the chain&apos;s base frame (default (0, 0, -9.80665): base z up)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="gravity_z" valueReference="109" description="Gravity in the chain&apos;s base frame (default (0, 0, -9.80665): base z up)" causality="parameter" variability="fixed">
      <Real unit="m/s2" start="-9.80665"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="x" valueReference="22" description="End-effector x (base frame)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="y" valueReference="23" description="End-effector y (base frame)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="z" valueReference="24" description="End-effector z (base frame)" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="kinetic_energy" valueReference="30" description="Kinetic energy qd&apos; M qd / 2" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="potential_energy" valueReference="31" description="Gravitational potential energy (zero at the base origin&apos;s height)" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="stop_energy" valueReference="32" description="Elastic energy stored in the mechanical stops" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="input_work" valueReference="33" description="Work done on the arm by the spring and interaction torques" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="friction_loss" valueReference="34" description="Energy dissipated by joint friction" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="stop_loss" valueReference="35" description="Energy dissipated in the stops&apos; dampers" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="energy_balance" valueReference="36" description="Stored + dissipated - input work: constant up to the integration error" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="chain" valueReference="100" description="Built-in chain; body defaults and stops come from it" causality="parameter" variability="fixed">
      <Enumeration declaredType="ChainSelect" start="3"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="stop_stiffness" valueReference="110" description="Stiffness of the mechanical stops (default 2e4)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="20000.0"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="stop_damping" valueReference="111" description="Damping of the stops while in contact (default 20)" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="20.0"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="internal_step" valueReference="112" description="RK4 step near and in stop contact (default 0.25 ms)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.00025"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="free_step" valueReference="116" description="RK4 step while every joint is clear of its stops (default 1 ms)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.001"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="max_step_angle" valueReference="117" description="Largest joint rotation per RK4 substep (default 0.01 rad)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.01"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="45" dependencies=""/>
      <Unknown index="62" dependencies=""/>
      <Unknown index="63" dependencies=""/>
      <Unknown index="64" dependencies=""/>
      <Unknown index="65" dependencies=""/>
      <Unknown index="66" dependencies=""/>
      <Unknown index="67" dependencies=""/>
      <Unknown index="68" dependencies=""/>
      <Unknown index="69" dependencies=""/>
      <Unknown index="70" dependencies=""/>
      <Unknown index="71" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
