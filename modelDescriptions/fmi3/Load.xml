<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Load" instantiationToken="{exocosim-Load-0.1.0-2}" description="SEA bench load: wall (rigid or on a compliant fixture), 3 kg pendulum on a 0.6 m rod, free, constant resistive torque" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Load" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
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
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
      <DisplayUnit name="g.cm2" factor="10000000.0"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000.0"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="LoadMode" description="Load attached to the spring&apos;s far side">
      <Item name="wall" value="1" description="infinite inertia: far side held at zero (or on the fixture stiffness)"/>
      <Item name="finite_inertia" value="2" description="mass on a rod under gravity (see finite_load)"/>
      <Item name="free" value="3" description="only the attached parts&apos; inertia"/>
      <Item name="constant_torque" value="4" description="constant resistive torque plus the attached inertia (Table 3.1)"/>
    </EnumerationType>
    <EnumerationType name="FiniteLoad" description="Body of the finite inertial load">
      <Item name="rod_and_mass" value="1" description="3 kg at the end of a 0.6 m steel rod (thesis 3.1.2)"/>
      <Item name="table_2_7_load_body" value="2" description="6.5 kg load body of the multibody model (Table 2.7)"/>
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
    <Float64 name="torque" valueReference="1" description="Spring torque on the load (positive drives it forward)" causality="input" variability="continuous" unit="N.m" min="-10000.0" max="10000.0" start="0.0"/>
    <Float64 name="angle" valueReference="10" description="Load-side angle (0: rod hanging straight down)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="speed" valueReference="11" description="Load-side speed" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="acceleration" valueReference="12" description="Load-side acceleration" causality="output" variability="continuous" unit="rad/s2"/>
    <Float64 name="reaction_torque" valueReference="13" description="Wall: torque the wall (fixture, torsiometer) supplies; otherwise gravity + resistive torque" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="gravity_torque" valueReference="14" description="Gravity torque m*g*l_cg*sin(angle)*cos(axis_tilt), opposing positive angle" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="kinetic_energy" valueReference="15" description="Kinetic energy of the moving load side" causality="output" variability="continuous" unit="J"/>
    <Float64 name="potential_energy" valueReference="16" description="Potential energy: gravity, resistive torque work, fixture spring" causality="output" variability="continuous" unit="J"/>
    <Float64 name="inertia" valueReference="17" description="Moving inertia about the joint axis (wall: the attached parts on the fixture)" causality="output" variability="continuous" unit="kg.m2"/>
    <Enumeration name="mode" valueReference="100" description="Load mode" causality="parameter" variability="fixed" declaredType="LoadMode" start="1"/>
    <Enumeration name="finite_load" valueReference="120" description="Body of the finite inertial load; constants not set explicitly come from it" causality="parameter" variability="fixed" declaredType="FiniteLoad" start="1"/>
    <Boolean name="gravity" valueReference="121" description="Whether gravity acts (finite_inertia mode)" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="initial_angle" valueReference="122" description="Load angle at the start (ignored on a rigid wall)" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="initial_speed" valueReference="123" description="Load speed at the start (ignored on a rigid wall)" causality="parameter" variability="fixed" unit="rad/s" start="0.0"/>
    <Float64 name="mass" valueReference="101" description="Point mass at the rod end (3.1.2: 3 kg)" causality="parameter" variability="fixed" unit="kg" start="3.0"/>
    <Float64 name="mass_distance" valueReference="102" description="Distance of the mass&apos;s centre from the joint axis (3.1.2: 0.6 m)" causality="parameter" variability="fixed" unit="m" start="0.6"/>
    <Float64 name="mass_inertia" valueReference="103" description="The mass&apos;s own inertia about its centre" causality="parameter" variability="fixed" unit="kg.m2" start="0.0"/>
    <Float64 name="rod_length" valueReference="104" description="Rod length (3.1.2: 0.6 m)" causality="parameter" variability="fixed" unit="m" start="0.6"/>
    <Float64 name="rod_mass" valueReference="105" description="Rod mass (assumed solid steel, 12 mm diameter: 0.533 kg)" causality="parameter" variability="fixed" unit="kg" start="0.5326884503426853"/>
    <Float64 name="gravity_acceleration" valueReference="106" description="Gravitational acceleration" causality="parameter" variability="fixed" unit="m/s2" start="9.81"/>
    <Float64 name="axis_tilt" valueReference="107" description="Tilt of the joint axis from horizontal (0: full pendulum)" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="attached_inertia" valueReference="108" description="Inertia of the parts turning with the load side (assumed 0.01)" causality="parameter" variability="fixed" unit="kg.m2" start="0.01"/>
    <Float64 name="resistive_torque" valueReference="109" description="Resistive torque in constant_torque mode (Table 3.1: 0, 25, 15, 35)" causality="parameter" variability="fixed" unit="N.m" start="0.0"/>
    <Float64 name="fixture_stiffness" valueReference="110" description="Wall mode: stiffness of the fixture to ground (0: rigid wall)" causality="parameter" variability="fixed" unit="N.m/rad" start="0.0"/>
    <Float64 name="fixture_damping" valueReference="111" description="Wall mode: damping of the fixture" causality="parameter" variability="fixed" unit="N.m.s/rad" start="0.0"/>
    <Float64 name="internal_step" valueReference="112" description="Fixed internal RK4 step" causality="parameter" variability="fixed" unit="s" start="0.0001"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies="1"/>
    <Output valueReference="13" dependencies="1"/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies=""/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
  </ModelStructure>
</fmiModelDescription>
