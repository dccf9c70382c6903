<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="InteractionTorque" instantiationToken="{exocosim-InteractionTorque-0.1.0-1}" description="The patient&apos;s push-and-release torque on each joint (raised-cosine rise and release)" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="InteractionTorque" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="mN.m" factor="1000.0"/>
    </Unit>
    <Unit name="N.m.s">
      <BaseUnit kg="1" m="2" s="-1"/>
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
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="interaction_torque_1" valueReference="1" description="Patient&apos;s torque on joint 1, positive forward" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="impulse_1" valueReference="4" description="Impulse of the push on joint 1 [N.m.s]" causality="output" variability="continuous" unit="N.m.s"/>
    <Float64 name="push_start_1" valueReference="110" description="Start of the push on joint 1" causality="parameter" variability="fixed" unit="s" start="2.0"/>
    <Float64 name="push_duration_1" valueReference="113" description="Push on joint 1 from start of rise to end of release" causality="parameter" variability="fixed" unit="s" min="0.0" start="1.0"/>
    <Float64 name="push_torque_1" valueReference="116" description="Plateau torque of the push on joint 1" causality="parameter" variability="fixed" unit="N.m" start="5.0"/>
    <Float64 name="push_ramp_1" valueReference="119" description="Rise and release time of the push on joint 1" causality="parameter" variability="fixed" unit="s" min="0.0" start="0.2"/>
    <Float64 name="interaction_torque_2" valueReference="2" description="Patient&apos;s torque on joint 2, positive forward" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="impulse_2" valueReference="5" description="Impulse of the push on joint 2 [N.m.s]" causality="output" variability="continuous" unit="N.m.s"/>
    <Float64 name="push_start_2" valueReference="111" description="Start of the push on joint 2" causality="parameter" variability="fixed" unit="s" start="4.5"/>
    <Float64 name="push_duration_2" valueReference="114" description="Push on joint 2 from start of rise to end of release" causality="parameter" variability="fixed" unit="s" min="0.0" start="1.0"/>
    <Float64 name="push_torque_2" valueReference="117" description="Plateau torque of the push on joint 2" causality="parameter" variability="fixed" unit="N.m" start="5.0"/>
    <Float64 name="push_ramp_2" valueReference="120" description="Rise and release time of the push on joint 2" causality="parameter" variability="fixed" unit="s" min="0.0" start="0.2"/>
    <Float64 name="interaction_torque_3" valueReference="3" description="Patient&apos;s torque on joint 3, positive forward" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="impulse_3" valueReference="6" description="Impulse of the push on joint 3 [N.m.s]" causality="output" variability="continuous" unit="N.m.s"/>
    <Float64 name="push_start_3" valueReference="112" description="Start of the push on joint 3" causality="parameter" variability="fixed" unit="s" start="7.0"/>
    <Float64 name="push_duration_3" valueReference="115" description="Push on joint 3 from start of rise to end of release" causality="parameter" variability="fixed" unit="s" min="0.0" start="1.0"/>
    <Float64 name="push_torque_3" valueReference="118" description="Plateau torque of the push on joint 3" causality="parameter" variability="fixed" unit="N.m" start="5.0"/>
    <Float64 name="push_ramp_3" valueReference="121" description="Rise and release time of the push on joint 3" causality="parameter" variability="fixed" unit="s" min="0.0" start="0.2"/>
    <Float64 name="gain" valueReference="100" description="Scale of every torque (0: no patient)" causality="parameter" variability="tunable" start="1.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
