<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Spring" guid="{exocosim-Spring-0.1.0-2}" description="SEA torsional compliant element (STA, SPT2P, SPT1P, FSJ45A01-04) with AksIM-2 encoder-pair torque sensing" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Spring" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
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
    <SimpleType name="SpringPreset" description="Compliant element (thesis Table 2.6 and Tables 3.5-3.8)">
      <Enumeration>
        <Item name="STA" value="1" description="steel star, EC90, 1073 N.m/rad"/>
        <Item name="SPT2P" value="2" description="titanium spiral two pins, EC90, 385 N.m/rad"/>
        <Item name="SPT1P" value="3" description="titanium spiral single pin, EC45, 988 N.m/rad"/>
        <Item name="FSJ45A01" value="4" description="3-dof bench joint 1, 901.52 N.m/rad"/>
        <Item name="FSJ45A02" value="5" description="3-dof bench joint 2, 838.02 N.m/rad"/>
        <Item name="FSJ45A03" value="6" description="3-dof bench joint 3, 950.05 N.m/rad"/>
        <Item name="FSJ45A04" value="7" description="3-dof bench joint 4, 987.14 N.m/rad"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="EncoderMounting" description="How the load-side encoder faces the gear-side one">
      <Enumeration>
        <Item name="parallel" value="1" description="reads +theta: delta = reading1 - reading2 (EC90 actuators)"/>
        <Item name="specular" value="2" description="reads -theta: delta = reading1 + reading2 (EC45 actuators)"/>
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
    <ScalarVariable name="gear_angle" valueReference="1" description="Gear output (spring input side) angle" causality="input" variability="continuous">
      <Real unit="rad" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="gear_speed" valueReference="2" description="Gear output speed" causality="input" variability="continuous">
      <Real unit="rad/s" min="-10000.0" max="10000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="load_angle" valueReference="3" description="Load-side angle" causality="input" variability="continuous">
      <Real unit="rad" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="load_speed" valueReference="4" description="Load-side speed" causality="input" variability="continuous">
      <Real unit="rad/s" min="-10000.0" max="10000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="torque" valueReference="10" description="Physical spring torque K*delta + c*delta_rate + hysteresis (acts against the gear, drives the load)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="deflection" valueReference="11" description="True deflection gear_angle - load_angle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="deflection_rate" valueReference="12" description="Deflection rate" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="sensed_deflection" valueReference="13" description="Deflection from the two quantised, wrapped AksIM-2 readings" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="sensed_torque" valueReference="14" description="Torque as the bench senses it: configured_stiffness * sensed_deflection" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="gear_encoder_ticks" valueReference="15" description="Raw gear-side encoder reading [ticks]" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="load_encoder_ticks" valueReference="16" description="Raw load-side encoder reading [ticks]" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="potential_energy" valueReference="17" description="Elastic energy K*delta^2/2" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="dissipated_energy" valueReference="18" description="Energy dissipated by hysteresis since the start" causality="output" variability="continuous">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="preset" valueReference="100" description="Compliant element preset; values not set explicitly come from it" causality="parameter" variability="fixed">
      <Enumeration declaredType="SpringPreset" start="3"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="encoder_bits" valueReference="120" description="AksIM-2 resolution in bits (preset: 18 on EC90 springs, 20 on EC45 ones)" causality="parameter" variability="fixed">
      <Integer min="8" max="24" start="20"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="load_encoder_mounting" valueReference="121" description="Mounting of the load-side encoder (preset: parallel on EC90, specular on EC45)" causality="parameter" variability="fixed">
      <Enumeration declaredType="EncoderMounting" start="2"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="stiffness" valueReference="101" description="Torsional stiffness K (preset: Table 2.6 / Tables 3.5-3.8)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="988.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="damping" valueReference="102" description="Viscous damping across the spring" causality="parameter" variability="fixed">
      <Real unit="N.m.s/rad" start="1.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="hysteresis_torque" valueReference="103" description="Dahl hysteresis half-width (0 = no hysteresis)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="hysteresis_stiffness" valueReference="104" description="Dahl initial slope (default: the stiffness)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="988.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="configured_stiffness" valueReference="105" description="Stiffness the bench uses for tau = K*delta (default: the stiffness)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="988.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="gear_encoder_offset" valueReference="106" description="Zero offset of the gear-side encoder" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="load_encoder_offset" valueReference="107" description="Zero offset of the load-side encoder" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies="2 3 4 5"/>
      <Unknown index="7" dependencies="2 4"/>
      <Unknown index="8" dependencies="3 5"/>
      <Unknown index="9" dependencies="2 4"/>
      <Unknown index="10" dependencies="2 4"/>
      <Unknown index="11" dependencies="2"/>
      <Unknown index="12" dependencies="4"/>
      <Unknown index="13" dependencies="2 4"/>
      <Unknown index="14" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
