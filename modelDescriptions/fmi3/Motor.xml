<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Motor" instantiationToken="{exocosim-Motor-0.1.0-2}" description="Maxon flat BLDC (EC 45 / EC 90 flat) driven in current mode by an ESCON 70/10" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Motor" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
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
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="H">
      <BaseUnit kg="1" m="2" s="-2" A="-2"/>
      <DisplayUnit name="mH" factor="1000.0"/>
    </Unit>
    <Unit name="N.m/A">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
    </Unit>
    <Unit name="V.s/rad">
      <BaseUnit kg="1" m="2" s="-2" A="-1" rad="-1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
      <DisplayUnit name="g.cm2" factor="10000000.0"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="MotorPreset" description="Maxon flat BLDC datasheet preset">
      <Item name="EC45flat" value="1" description="Maxon EC 45 flat, 24 V (thesis Table 2.1, 2.4)"/>
      <Item name="EC90flat" value="2" description="Maxon EC 90 flat, 24 V (thesis Table 2.1, 2.3)"/>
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
    <Float64 name="current_command" valueReference="1" description="Current command to the drive (ESCON in current mode)" causality="input" variability="continuous" unit="A" min="-1000.0" max="1000.0" start="0.0"/>
    <Float64 name="load_torque" valueReference="2" description="Torque the gear exerts on the shaft; positive opposes positive rotation" causality="input" variability="continuous" unit="N.m" min="-1000.0" max="1000.0" start="0.0"/>
    <Float64 name="angle" valueReference="10" description="Shaft angle (unwrapped)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="speed" valueReference="11" description="Shaft speed" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="torque" valueReference="12" description="Electromagnetic torque k_t*i" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="current" valueReference="13" description="Actual winding current" causality="output" variability="continuous" unit="A"/>
    <Float64 name="terminal_voltage" valueReference="14" description="Terminal voltage R*i + L*di/dt + k_e*w" causality="output" variability="continuous" unit="V"/>
    <Float64 name="acceleration" valueReference="15" description="Shaft angular acceleration" causality="output" variability="continuous" unit="rad/s2"/>
    <Float64 name="friction_torque" valueReference="16" description="Friction torque opposing positive rotation" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="electrical_power" valueReference="17" description="Electrical power V*i drawn from the drive" causality="output" variability="continuous" unit="W"/>
    <Float64 name="electrical_energy" valueReference="18" description="Integral of V*i" causality="output" variability="continuous" unit="J"/>
    <Float64 name="copper_loss" valueReference="19" description="Integral of R*i^2" causality="output" variability="continuous" unit="J"/>
    <Float64 name="friction_loss" valueReference="20" description="Integral of friction torque * speed" causality="output" variability="continuous" unit="J"/>
    <Float64 name="load_work" valueReference="21" description="Mechanical work delivered to the load through the shaft" causality="output" variability="continuous" unit="J"/>
    <Float64 name="kinetic_energy" valueReference="22" description="Kinetic energy of the rotor and lumped inertia" causality="output" variability="continuous" unit="J"/>
    <Boolean name="thermal_warning" valueReference="23" description="Filtered current above the nominal (max continuous) current" causality="output" variability="discrete"/>
    <Boolean name="current_limited" valueReference="24" description="The supply voltage or drive limit is clamping the current command" causality="output" variability="discrete"/>
    <Enumeration name="preset" valueReference="100" description="Datasheet preset; constants not set explicitly come from it" causality="parameter" variability="fixed" declaredType="MotorPreset" start="1"/>
    <Float64 name="initial_angle" valueReference="120" description="Shaft angle at the start" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="initial_speed" valueReference="121" description="Shaft speed at the start" causality="parameter" variability="fixed" unit="rad/s" start="0.0"/>
    <Float64 name="supply_voltage" valueReference="101" description="Drive supply voltage (Table 2.1: 24 V)" causality="parameter" variability="fixed" unit="V" start="24.0"/>
    <Float64 name="terminal_resistance" valueReference="102" description="Terminal resistance phase-phase (Table 2.1)" causality="parameter" variability="fixed" unit="Ohm" start="0.573"/>
    <Float64 name="terminal_inductance" valueReference="103" description="Terminal inductance phase-phase (Table 2.1)" causality="parameter" variability="fixed" unit="H" start="0.000301"/>
    <Float64 name="torque_constant" valueReference="104" description="Torque constant k_t (Table 2.1)" causality="parameter" variability="fixed" unit="N.m/A" start="0.0404"/>
    <Float64 name="back_emf_constant" valueReference="105" description="Back-EMF constant k_e = 1/speed constant (Table 2.1)" causality="parameter" variability="fixed" unit="V.s/rad" start="0.04046312112505814"/>
    <Float64 name="rotor_inertia" valueReference="106" description="Rotor inertia (Table 2.1)" causality="parameter" variability="fixed" unit="kg.m2" start="1.81e-5"/>
    <Float64 name="extra_inertia" valueReference="107" description="Inertia lumped onto the shaft, e.g. the harmonic drive wave generator" causality="parameter" variability="fixed" unit="kg.m2" start="0.0"/>
    <Float64 name="current_time_constant" valueReference="108" description="Current (torque) loop time constant (thesis: the mechanical time constant)" causality="parameter" variability="fixed" unit="s" start="0.00635"/>
    <Float64 name="drive_current_limit" valueReference="109" description="Peak output current of the ESCON 70/10 drive" causality="parameter" variability="fixed" unit="A" start="30.0"/>
    <Float64 name="no_load_current" valueReference="110" description="No-load current I0 (Table 2.1)" causality="parameter" variability="fixed" unit="A" start="0.27"/>
    <Float64 name="coulomb_friction_torque" valueReference="111" description="Coulomb friction torque (preset k_t*I0)" causality="parameter" variability="fixed" unit="N.m" start="0.010908000000000001"/>
    <Float64 name="viscous_friction" valueReference="112" description="Viscous friction" causality="parameter" variability="fixed" unit="N.m.s/rad" start="0.0"/>
    <Float64 name="friction_regularisation_speed" valueReference="113" description="Speed below which the Coulomb friction is smoothed" causality="parameter" variability="fixed" unit="rad/s" start="1.0"/>
    <Float64 name="nominal_current" valueReference="114" description="Nominal (max continuous) current: thermal warning threshold (Table 2.1)" causality="parameter" variability="fixed" unit="A" start="3.96"/>
    <Float64 name="thermal_time_constant" valueReference="115" description="Time constant of the filtered i^2 for the thermal warning (assumed)" causality="parameter" variability="fixed" unit="s" start="20.0"/>
    <Float64 name="internal_step" valueReference="116" description="RK4 step where the exact step does not apply (supply switching within a step)" causality="parameter" variability="fixed" unit="s" start="0.0001"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies="1"/>
    <Output valueReference="15" dependencies="2"/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies="1"/>
    <Output valueReference="18" dependencies=""/>
    <Output valueReference="19" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <Output valueReference="21" dependencies=""/>
    <Output valueReference="22" dependencies=""/>
    <Output valueReference="23" dependencies=""/>
    <Output valueReference="24" dependencies="1"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="18"/>
    <InitialUnknown valueReference="19"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
  </ModelStructure>
</fmiModelDescription>
