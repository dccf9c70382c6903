<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SignalSource" guid="{exocosim-SignalSource-0.1.0-2}" description="Bench stimulus: constant, step, sine, linear/logarithmic (bidirectional) chirp, slope-limited ramped steps, CSV table" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="SignalSource" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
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
    <SimpleType name="Waveform" description="Signal shape">
      <Enumeration>
        <Item name="constant" value="1" description="y = offset"/>
        <Item name="step" value="2" description="initial_value, then final_value from step_time on"/>
        <Item name="sine" value="3" description="offset + amplitude*sin(2*pi*sine_frequency*t + sine_phase)"/>
        <Item name="chirp" value="4" description="swept cosine f0 -&gt; f1 over duration (thesis 3.1.2)"/>
        <Item name="ramped_steps" value="5" description="steps of ramp_steps approached at ramp_slope (thesis 2.5.1)"/>
        <Item name="table" value="6" description="linear interpolation of the CSV table_file"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Sweep" description="Frequency law of the chirp">
      <Enumeration>
        <Item name="linear" value="1" description="f = f0 + (f1 - f0)*tau/T"/>
        <Item name="logarithmic" value="2" description="f = f0*(f1/f0)^(tau/T)"/>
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
    <ScalarVariable name="y" valueReference="1" description="The signal (for the bench: the current command in A)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="frequency" valueReference="2" description="Instantaneous frequency (chirp), the sine&apos;s frequency, else 0" causality="output" variability="continuous">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="waveform" valueReference="100" description="Signal shape" causality="parameter" variability="fixed">
      <Enumeration declaredType="Waveform" start="4"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="amplitude" valueReference="101" description="Amplitude (sine, chirp)" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="offset" valueReference="102" description="Offset (sine, chirp) and the constant&apos;s value" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="f0" valueReference="103" description="Chirp start frequency (&gt; 0 for the logarithmic sweep)" causality="parameter" variability="fixed">
      <Real unit="Hz" start="0.1"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="f1" valueReference="104" description="Chirp target frequency (thesis: 20 Hz)" causality="parameter" variability="fixed">
      <Real unit="Hz" start="20.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="duration" valueReference="105" description="Chirp period (bidirectional: up and down together); the chirp repeats after it" causality="parameter" variability="fixed">
      <Real unit="s" start="120.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="initial_phase" valueReference="106" description="Chirp phase at t = 0 (0: the swept cosine starts at its maximum)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="sweep" valueReference="107" description="Chirp frequency law" causality="parameter" variability="fixed">
      <Enumeration declaredType="Sweep" start="2"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="bidirectional" valueReference="108" description="Chirp sweeps up in the first half of duration and mirrored down in the second (thesis 3.1.2)" causality="parameter" variability="fixed">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="sine_frequency" valueReference="109" description="Sine frequency" causality="parameter" variability="fixed">
      <Real unit="Hz" start="1.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="sine_phase" valueReference="110" description="Sine phase at t = 0" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="step_time" valueReference="111" description="Time of the step" causality="parameter" variability="fixed">
      <Real unit="s" start="1.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="initial_value" valueReference="112" description="Value before the step / before the first ramped step" causality="parameter" variability="fixed">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="final_value" valueReference="113" description="Value after the step" causality="parameter" variability="fixed">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="ramp_steps" valueReference="114" description="Ramped steps as &quot;t1:v1;t2:v2;...&quot; (times in s, non-decreasing)" causality="parameter" variability="fixed">
      <String start="1:-4;5:4;10:-4;15:0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="ramp_slope" valueReference="115" description="Slope limit of the ramped steps [units/s, A/s for a current] (&gt; 0)" causality="parameter" variability="fixed">
      <Real start="4.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="table_file" valueReference="116" description="CSV (time,value) for the table waveform; relative paths are in the FMU&apos;s resources/" causality="parameter" variability="fixed">
      <String start="ramp_-4A_4A.csv"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
