<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="HarmonicDrive" instantiationToken="{exocosim-HarmonicDrive-0.1.0-1}" description="Harmonic Drive CSD-17-2A-100: ratio 100, torque-dependent efficiency, losses against the power flow" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="HarmonicDrive" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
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
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
  </UnitDefinitions>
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
    <Float64 name="motor_angle" valueReference="1" description="Wave generator (motor shaft) angle" causality="input" variability="continuous" unit="rad" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    <Float64 name="motor_speed" valueReference="2" description="Wave generator (motor shaft) speed" causality="input" variability="continuous" unit="rad/s" min="-10000.0" max="10000.0" start="0.0"/>
    <Float64 name="output_torque" valueReference="3" description="Torque the spring exerts on the output flange; positive opposes positive rotation" causality="input" variability="continuous" unit="N.m" min="-10000.0" max="10000.0" start="0.0"/>
    <Float64 name="output_angle" valueReference="10" description="Output flange angle = motor angle / N" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="output_speed" valueReference="11" description="Output flange speed = motor speed / N" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="shaft_torque" valueReference="12" description="Load torque reflected onto the motor shaft, losses included" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="power_loss" valueReference="13" description="Power dissipated in the gear" causality="output" variability="continuous" unit="W"/>
    <Float64 name="efficiency" valueReference="14" description="Efficiency at the present output torque (K-V curve times the nominal efficiency)" causality="output" variability="continuous"/>
    <Float64 name="ratio" valueReference="101" description="Reduction ratio N (Table 2.5: 100)" causality="parameter" variability="fixed" start="100.0"/>
    <Float64 name="nominal_output_torque" valueReference="102" description="Output torque at which the nominal efficiency holds (Table 2.5: 15.997 N.m)" causality="parameter" variability="fixed" unit="N.m" start="15.997"/>
    <Float64 name="nominal_efficiency" valueReference="103" description="Efficiency at the nominal output torque (Table 2.5: 0.77)" causality="parameter" variability="fixed" start="0.77"/>
    <Float64 name="efficiency_correction" valueReference="104" description="Speed/temperature correction factor on the efficiency (1 = 25 degC curve)" causality="parameter" variability="fixed" start="1.0"/>
    <Float64 name="no_load_input_torque" valueReference="105" description="Input shaft torque at no load (Table 2.5: 0.014 N.m)" causality="parameter" variability="fixed" unit="N.m" start="0.014"/>
    <Float64 name="regularisation_speed" valueReference="106" description="Motor-side speed over which loss direction and no-load friction blend through zero" causality="parameter" variability="fixed" unit="rad/s" start="20.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="1"/>
    <Output valueReference="11" dependencies="2"/>
    <Output valueReference="12" dependencies="2 3"/>
    <Output valueReference="13" dependencies="2 3"/>
    <Output valueReference="14" dependencies="3"/>
    <InitialUnknown valueReference="10"/>
    <InitialUnknown valueReference="11"/>
    <InitialUnknown valueReference="12"/>
    <InitialUnknown valueReference="13"/>
    <InitialUnknown valueReference="14"/>
  </ModelStructure>
</fmiModelDescription>
