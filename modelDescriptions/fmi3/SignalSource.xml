<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="SignalSource" instantiationToken="{exocosim-SignalSource-0.1.0-2}" description="Bench stimulus: constant, step, sine, linear/logarithmic (bidirectional) chirp, slope-limited ramped steps, CSV table" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="SignalSource" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Waveform" description="Signal shape">
      <Item name="constant" value="1" description="y = offset"/>
      <Item name="step" value="2" description="initial_value, then final_value from step_time on"/>
      <Item name="sine" value="3" description="offset + amplitude*sin(2*pi*sine_frequency*t + sine_phase)"/>
      <Item name="chirp" value="4" description="swept cosine f0 -&gt; f1 over duration (thesis 3.1.2)"/>
      <Item name="ramped_steps" value="5" description="steps of ramp_steps approached at ramp_slope (thesis 2.5.1)"/>
      <Item name="table" value="6" description="linear interpolation of the CSV table_file"/>
    </EnumerationType>
    <EnumerationType name="Sweep" description="Frequency law of the chirp">
      <Item name="linear" value="1" description="f = f0 + (f1 - f0)*tau/T"/>
      <Item name="logarithmic" value="2" description="f = f0*(f1/f0)^(tau/T)"/>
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
    <Float64 name="y" valueReference="1" description="The signal (for the bench: the current command in A)" causality="output" variability="continuous"/>
    <Float64 name="frequency" valueReference="2" description="Instantaneous frequency (chirp), the sine&apos;s frequency, else 0" causality="output" variability="continuous" unit="Hz"/>
    <Enumeration name="waveform" valueReference="100" description="Signal shape" causality="parameter" variability="fixed" declaredType="Waveform" start="4"/>
    <Float64 name="amplitude" valueReference="101" description="Amplitude (sine, chirp)" causality="parameter" variability="fixed" start="1.0"/>
    <Float64 name="offset" valueReference="102" description="Offset (sine, chirp) and the constant&apos;s value" causality="parameter" variability="fixed" start="0.0"/>
    <Float64 name="f0" valueReference="103" description="Chirp start frequency (&gt; 0 for the logarithmic sweep)" causality="parameter" variability="fixed" unit="Hz" start="0.1"/>
    <Float64 name="f1" valueReference="104" description="Chirp target frequency (thesis: 20 Hz)" causality="parameter" variability="fixed" unit="Hz" start="20.0"/>
    <Float64 name="duration" valueReference="105" description="Chirp period (bidirectional: up and down together); the chirp repeats after it" causality="parameter" variability="fixed" unit="s" start="120.0"/>
    <Float64 name="initial_phase" valueReference="106" description="Chirp phase at t = 0 (0: the swept cosine starts at its maximum)" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Enumeration name="sweep" valueReference="107" description="Chirp frequency law" causality="parameter" variability="fixed" declaredType="Sweep" start="2"/>
    <Boolean name="bidirectional" valueReference="108" description="Chirp sweeps up in the first half of duration and mirrored down in the second (thesis 3.1.2)" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="sine_frequency" valueReference="109" description="Sine frequency" causality="parameter" variability="fixed" unit="Hz" start="1.0"/>
    <Float64 name="sine_phase" valueReference="110" description="Sine phase at t = 0" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="step_time" valueReference="111" description="Time of the step" causality="parameter" variability="fixed" unit="s" start="1.0"/>
    <Float64 name="initial_value" valueReference="112" description="Value before the step / before the first ramped step" causality="parameter" variability="fixed" start="0.0"/>
    <Float64 name="final_value" valueReference="113" description="Value after the step" causality="parameter" variability="fixed" start="1.0"/>
    <String name="ramp_steps" valueReference="114" description="Ramped steps as &quot;t1:v1;t2:v2;...&quot; (times in s, non-decreasing)" causality="parameter" variability="fixed">
      <Start value="1:-4;5:4;10:-4;15:0"/>
    </String>
    <Float64 name="ramp_slope" valueReference="115" description="Slope limit of the ramped steps [units/s, A/s for a current] (&gt; 0)" causality="parameter" variability="fixed" start="4.0"/>
    <String name="table_file" valueReference="116" description="CSV (time,value) for the table waveform; relative paths are in the FMU&apos;s resources/" causality="parameter" variability="fixed">
      <Start value="ramp_-4A_4A.csv"/>
    </String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/>
    <Output valueReference="2" dependencies=""/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
