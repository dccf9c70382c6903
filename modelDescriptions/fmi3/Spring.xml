<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Spring" instantiationToken="{exocosim-Spring-0.1.0-2}" description="SEA torsional compliant element (STA, SPT2P, SPT1P, FSJ45A01-04) with AksIM-2 encoder-pair torque sensing" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Spring" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.54929658551372"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="mN.m" factor="1000.0"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="SpringPreset" description="Compliant element (thesis Table 2.6 and Tables 3.5-3.8)">
      <Item name="STA" value="1" description="steel star, EC90, 1073 N.m/rad"/>
      <Item name="SPT2P" value="2" description="titanium spiral two pins, EC90, 385 N.m/rad"/>
      <Item name="SPT1P" value="3" description="titanium spiral single pin, EC45, 988 N.m/rad"/>
      <Item name="FSJ45A01" value="4" description="3-dof bench joint 1, 901.52 N.m/rad"/>
      <Item name="FSJ45A02" value="5" description="3-dof bench joint 2, 838.02 N.m/rad"/>
      <Item name="FSJ45A03" value="6" description="3-dof bench joint 3, 950.05 N.m/rad"/>
      <Item name="FSJ45A04" value="7" description="3-dof bench joint 4, 987.14 N.m/rad"/>
    </EnumerationType>
    <EnumerationType name="EncoderMounting" description="How the load-side encoder faces the gear-side one">
      <Item name="parallel" value="1" description="reads +theta: delta = reading1 - reading2 (EC90 actuators)"/>
      <Item name="specular" value="2" description="reads -theta: delta = reading1 + reading2 (EC45 actuators)"/>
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
    <Float64 name="gear_angle" valueReference="1" description="Gear output (spring input side) angle" causality="input" variability="continuous" unit="rad" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    <Float64 name="gear_speed" valueReference="2" description="Gear output speed" causality="input" variability="continuous" unit="rad/s" min="-10000.0" max="10000.0" start="0.0"/>
    <Float64 name="load_angle" valueReference="3" description="Load-side angle" causality="input" variability="continuous" unit="rad" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    <Float64 name="load_speed" valueReference="4" description="Load-side speed" causality="input" variability="continuous" unit="rad/s" min="-10000.0" max="10000.0" start="0.0"/>
    <Float64 name="torque" valueReference="10" description="Physical spring torque K*delta + c*delta_rate + hysteresis (acts against the gear, drives the load)" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="deflection" valueReference="11" description="True deflection gear_angle - load_angle" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="deflection_rate" valueReference="12" description="Deflection rate" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="sensed_deflection" valueReference="13" description="Deflection from the two quantised, wrapped AksIM-2 readings" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="sensed_torque" valueReference="14" description="Torque as the bench senses it: configured_stiffness * sensed_deflection" causality="output" variability="continuous" unit="N.m"/>
    <Int32 name="gear_encoder_ticks" valueReference="15" description="Raw gear-side encoder reading [ticks]" causality="output" variability="discrete"/>
    <Int32 name="load_encoder_ticks" valueReference="16" description="Raw load-side encoder reading [ticks]" causality="output" variability="discrete"/>
    <Float64 name="potential_energy" valueReference="17" description="Elastic energy K*delta^2/2" causality="output" variability="continuous" unit="J"/>
    <Float64 name="dissipated_energy" valueReference="18" description="Energy dissipated by hysteresis since the start" causality="output" variability="continuous" unit="J"/>
    <Enumeration name="preset" valueReference="100" description="Compliant element preset; values not set explicitly come from it" causality="parameter" variability="fixed" declaredType="SpringPreset" start="3"/>
    <Int32 name="encoder_bits" valueReference="120" description="AksIM-2 resolution in bits (preset: 18 on EC90 springs, 20 on EC45 ones)" causality="parameter" variability="fixed" min="8" max="24" start="20"/>
    <Enumeration name="load_encoder_mounting" valueReference="121" description="Mounting of the load-side encoder (preset: parallel on EC90, specular on EC45)" causality="parameter" variability="fixed" declaredType="EncoderMounting" start="2"/>
    <Float64 name="stiffness" valueReference="101" description="Torsional stiffness K (preset: Table 2.6 / Tables 3.5-3.8)" causality="parameter" variability="fixed" unit="N.m/rad" start="988.0"/>
    <Float64 name="damping" valueReference="102" description="Viscous damping across the spring" causality="parameter" variability="fixed" unit="N.m.s/rad" start="1.0"/>
    <Float64 name="hysteresis_torque" valueReference="103" description="Dahl hysteresis half-width (0 = no hysteresis)" causality="parameter" variability="fixed" unit="N.m" start="0.0"/>
    <Float64 name="hysteresis_stiffness" valueReference="104" description="Dahl initial slope (default: the stiffness)" causality="parameter" variability="fixed" unit="N.m/rad" start="988.0"/>
    <Float64 name="configured_stiffness" valueReference="105" description="Stiffness the bench uses for tau = K*delta (default: the stiffness)" causality="parameter" variability="fixed" unit="N.m/rad" start="988.0"/>
    <Float64 name="gear_encoder_offset" valueReference="106" description="Zero offset of the gear-side encoder" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="load_encoder_offset" valueReference="107" description="Zero offset of the load-side encoder" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="1 2 3 4"/>
    <Output valueReference="11" dependencies="1 3"/>
    <Output valueReference="12" dependencies="2 4"/>
    <Output valueReference="13" dependencies="1 3"/>
    <Output valueReference="14" dependencies="1 3"/>
    <Output valueReference="15" dependencies="1"/>
    <Output valueReference="16" dependencies="3"/>
    <Output valueReference="17" dependencies="1 3"/>
    <Output valueReference="18" dependencies=""/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
    <InitialUnknown valueReference="15"/>
    <InitialUnknown valueReference="16"/>
    <InitialUnknown valueReference="17"/>
    <InitialUnknown valueReference="18"/>
  </ModelStructure>
</fmiModelDescription>
