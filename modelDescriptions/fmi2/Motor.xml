<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Motor" guid="{exocosim-Motor-0.1.0-2}" description="Maxon flat BLDC (EC 45 / EC 90 flat) driven in current mode by an ESCON 70/10" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Motor" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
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
    <SimpleType name="MotorPreset" description="Maxon flat BLDC datasheet preset">
      <Enumeration>
        <Item name="EC45flat" value="1" description="Maxon EC 45 flat, 24 V (thesis Table 2.1, 2.4)"/>
        <Item name="EC90flat" value="2" description="Maxon EC 90 flat, 24 V (thesis Table 2.1, 2.3)"/>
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
    <ScalarVariable name="current_command" valueReference="1" description="Current command to the drive (ESCON in current mode)" causality="input" variability="continuous">
      <Real unit="A" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="load_torque" valueReference="2" description="Torque the gear exerts on the shaft; positive opposes positive rotation" causality="input" variability="continuous">
      <Real unit="N.m" min="-1000.0" max="1000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="angle" valueReference="10" description="Shaft angle (unwrapped)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="speed" valueReference="11" description="Shaft speed" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="torque" valueReference="12" description="Electromagnetic torque k_t*i" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="current" valueReference="13" description="Actual winding current" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="terminal_voltage" valueReference="14" description="Terminal voltage R*i + L*di/dt + k_e*w" causality="output" variability="continuous">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="acceleration" valueReference="15" description="Shaft angular acceleration" causality="output" variability="continuous">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="friction_torque" valueReference="16" description="Friction torque opposing positive rotation" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="electrical_power" valueReference="17" description="Electrical power V*i drawn from the drive" causality="output" variability="continuous">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="electrical_energy" valueReference="18" description="Integral of V*i" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="copper_loss" valueReference="19" description="Integral of R*i^2" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="friction_loss" valueReference="20" description="Integral of friction torque * speed" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="load_work" valueReference="21" description="Mechanical work delivered to the load through the shaft" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="kinetic_energy" valueReference="22" description="Kinetic energy of the rotor and lumped inertia" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="thermal_warning" valueReference="23" description="Filtered current above the nominal (max continuous) current" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="current_limited" valueReference="24" description="The supply voltage or drive limit is clamping the current command" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="preset" valueReference="100" description="Datasheet preset; constants not set explicitly come from it" causality="parameter" variability="fixed">
      <Enumeration declaredType="MotorPreset" start="1"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="initial_angle" valueReference="120" description="Shaft angle at the start" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="initial_speed" valueReference="121" description="Shaft speed at the start" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="supply_voltage" valueReference="101" description="Drive supply voltage (Table 2.1: 24 V)" causality="parameter" variability="fixed">
      <Real unit="V" start="24.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="terminal_resistance" valueReference="102" description="Terminal resistance phase-phase (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="Ohm" start="0.573"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="terminal_inductance" valueReference="103" description="Terminal inductance phase-phase (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="H" start="0.000301"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="torque_constant" valueReference="104" description="Torque constant k_t (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="N.m/A" start="0.0404"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="back_emf_constant" valueReference="105" description="Back-EMF constant k_e = 1/speed constant (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="V.s/rad" start="0.04046312112505814"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="rotor_inertia" valueReference="106" description="Rotor inertia (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="1.81e-5"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="extra_inertia" valueReference="107" description="Inertia lumped onto the shaft, e.g. the harmonic drive wave generator" causality="parameter" variability="fixed">
      <Real unit="kg.m2" start="0.0"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="current_time_constant" valueReference="108" description="Current (torque) loop time constant (thesis: the mechanical time constant)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.00635"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="drive_current_limit" valueReference="109" description="Peak output current of the ESCON 70/10 drive" causality="parameter" variability="fixed">
      <Real unit="A" start="30.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="no_load_current" valueReference="110" description="No-load current I0 (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="A" start="0.27"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="coulomb_friction_torque" valueReference="111" description="Coulomb friction torque (preset k_t*I0)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.010908000000000001"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="viscous_friction" valueReference="112" description="Viscous friction" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="friction_regularisation_speed" valueReference="113" description="Speed below which the Coulomb friction is smoothed" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="1.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="nominal_current" valueReference="114" description="Nominal (max continuous) current: thermal warning threshold (Table 2.1)" causality="parameter" variability="fixed">
      <Real unit="A" start="3.96"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="thermal_time_constant" valueReference="115" description="Time constant of the filtered i^2 for the thermal warning (assumed)" causality="parameter" variability="fixed">
      <Real unit="s" start="20.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="internal_step" valueReference="116" description="RK4 step where the exact step does not apply (supply switching within a step)" causality="parameter" variability="fixed">
      <Real unit="s" start="0.0001"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies="2"/>
      <Unknown index="9" dependencies="3"/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies="2"/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies="2"/>
    </Outputs>
    <InitialUnknowns>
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
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
