<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="HarmonicDrive" guid="{exocosim-HarmonicDrive-0.1.0-1}" description="Harmonic Drive CSD-17-2A-100: ratio 100, torque-dependent efficiency, losses against the power flow" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HarmonicDrive" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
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
    <!-- index 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="motor_angle" valueReference="1" description="Wave generator (motor shaft) angle" causality="input" variability="continuous">
      <Real unit="rad" min="-1000000000.0" max="1000000000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="motor_speed" valueReference="2" description="Wave generator (motor shaft) speed" causality="input" variability="continuous">
      <Real unit="rad/s" min="-10000.0" max="10000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="output_torque" valueReference="3" description="Torque the spring exerts on the output flange; positive opposes positive rotation" causality="input" variability="continuous">
      <Real unit="N.m" min="-10000.0" max="10000.0" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="output_angle" valueReference="10" description="Output flange angle = motor angle / N" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="output_speed" valueReference="11" description="Output flange speed = motor speed / N" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="shaft_torque" valueReference="12" description="Load torque reflected onto the motor shaft, losses included" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="power_loss" valueReference="13" description="Power dissipated in the gear" causality="output" variability="continuous">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="efficiency" valueReference="14" description="Efficiency at the present output torque (K-V curve times the nominal efficiency)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="ratio" valueReference="101" description="Reduction ratio N (Table 2.5: 100)" causality="parameter" variability="fixed">
      <Real start="100.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="nominal_output_torque" valueReference="102" description="Output torque at which the nominal efficiency holds (Table 2.5: 15.997 N.m)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="15.997"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="nominal_efficiency" valueReference="103" description="Efficiency at the nominal output torque (Table 2.5: 0.77)" causality="parameter" variability="fixed">
      <Real start="0.77"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="efficiency_correction" valueReference="104" description="Speed/temperature correction factor on the efficiency (1 = 25 degC curve)" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="no_load_input_torque" valueReference="105" description="Input shaft torque at no load (Table 2.5: 0.014 N.m)" causality="parameter" variability="fixed">
      <Real unit="N.m" start="0.014"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="regularisation_speed" valueReference="106" description="Motor-side speed over which loss direction and no-load friction blend through zero" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="20.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="2"/>
      <Unknown index="6" dependencies="3"/>
      <Unknown index="7" dependencies="3 4"/>
      <Unknown index="8" dependencies="3 4"/>
      <Unknown index="9" dependencies="4"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
