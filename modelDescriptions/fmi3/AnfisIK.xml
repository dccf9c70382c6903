<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="AnfisIK" instantiationToken="{exocosim-AnfisIK-0.1.0-2}" description="Inverse kinematics of the exoskeleton chains: ANFIS networks (shipped for the 2-dof case study, 2-dof test bench and 3-dof chain) refined on the forward kinematics by default, pure ANFIS with the thesis&apos;s moving average, analytic and differential IK for the 2-dof chains; joint limits, reachability and residual outputs" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="AnfisIK" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
      <DisplayUnit name="mm" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="IkMode" description="Inverse-kinematics method">
      <Item name="anfis" value="1" description="per-joint ANFIS networks from network_file alone, clamped (the thesis&apos;s method; any chain)"/>
      <Item name="analytic" value="2" description="analytic semi-recursive solution, branch nearest to the extrapolation (2-dof chains)"/>
      <Item name="differential" value="3" description="q(k) = q(k-1) + pinv(J) (p(k) - p(k-1)) [+ K dt (p(k-1) - p(q(k-1)))] (2-dof chains)"/>
      <Item name="anfis_refined" value="4" description="ANFIS output refined by damped Gauss-Newton (Levenberg-Marquardt) on the forward kinematics, within the joint limits, continuous with the previous output (default; any chain)"/>
    </EnumerationType>
    <EnumerationType name="ChainSelect" description="Built-in chain of the thesis">
      <Item name="case_study" value="1" description="2-dof scapular chain, case study (Tables 2.8, 2.10; standard DH)"/>
      <Item name="test_bench" value="2" description="2-dof scapular chain, test bench (Tables 2.11, 2.12; standard DH)"/>
      <Item name="spherical" value="3" description="3-dof spherical glenohumeral chain (Tables 2.13, 2.14; modified DH)"/>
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
    <Float64 name="x" valueReference="1" description="End-effector position x (all modes)" causality="input" variability="continuous" unit="m" min="-100.0" max="100.0" start="0.0"/>
    <Float64 name="y" valueReference="2" description="End-effector position y (all modes)" causality="input" variability="continuous" unit="m" min="-100.0" max="100.0" start="0.0"/>
    <Float64 name="z" valueReference="3" description="End-effector position z (all modes)" causality="input" variability="continuous" unit="m" min="-100.0" max="100.0" start="0.0"/>
    <Float64 name="roll" valueReference="4" description="ZYX roll (about z); used only with networks trained on RPY inputs" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="pitch" valueReference="5" description="ZYX pitch (about y); used only with networks trained on RPY inputs" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="yaw" valueReference="6" description="ZYX yaw (about x); used only with networks trained on RPY inputs" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="r12" valueReference="7" description="End-effector y axis, x component; read by continuous-input networks (the shipped ones), the refinement and the residuals" causality="input" variability="continuous" min="-2.0" max="2.0" start="0.0"/>
    <Float64 name="r22" valueReference="8" description="End-effector y axis, y component; read by continuous-input networks (the shipped ones), the refinement and the residuals" causality="input" variability="continuous" min="-2.0" max="2.0" start="0.0"/>
    <Float64 name="r32" valueReference="9" description="End-effector y axis, z component; read by continuous-input networks (the shipped ones), the refinement and the residuals" causality="input" variability="continuous" min="-2.0" max="2.0" start="0.0"/>
    <Float64 name="q1" valueReference="20" description="Joint angle 1, inside its limits, after the moving average (if any)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="q2" valueReference="21" description="Joint angle 2, inside its limits, after the moving average (if any)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="q3" valueReference="22" description="Joint angle 3, inside its limits, after the moving average (if any); 0 on 2-dof chains" causality="output" variability="continuous" unit="rad"/>
    <Boolean name="clamped" valueReference="23" description="True when the joint limits stopped this sample&apos;s IK result: a result outside them was clamped (anfis, analytic, differential), or a joint rests on a stop short of an unreachable pose (anfis_refined)" causality="output" variability="discrete"/>
    <Boolean name="reachable" valueReference="24" description="True when the output configuration reaches the pose inputs: position_residual &lt;= reach_tolerance and axis_residual &lt;= reach_tolerance / 0.25 m. In anfis_refined and analytic mode false means the pose is outside the chain&apos;s reach within its joint limits (the output is then the nearest configuration); in anfis and differential mode it also reflects the method&apos;s own error" causality="output" variability="discrete"/>
    <Float64 name="position_residual" valueReference="25" description="|p - FK(q)|: distance between the position inputs and the forward kinematics of the output" causality="output" variability="continuous" unit="m"/>
    <Float64 name="axis_residual" valueReference="26" description="Angle between the end-effector y axis of the inputs (r12..r32, or from roll/pitch/yaw for RPY networks) and that of FK(q); 0 when r12 = r22 = r32 = 0 (position-only target)" causality="output" variability="continuous" unit="rad"/>
    <Enumeration name="mode" valueReference="100" description="IK method; anfis_refined (default) and anfis take any chain, analytic and differential need a 2-dof chain" causality="parameter" variability="fixed" declaredType="IkMode" start="4"/>
    <Enumeration name="chain" valueReference="101" description="Built-in chain; in the ANFIS modes it selects the shipped network, and a network_file brings its own chain" causality="parameter" variability="fixed" declaredType="ChainSelect" start="3"/>
    <String name="network_file" valueReference="102" description="ANFIS network JSON (kinematics crate, format_version 1); absolute or relative to resources/; empty: resources/anfis-&lt;chain&gt;.json shipped in the FMU" causality="parameter" variability="fixed">
      <Start value=""/>
    </String>
    <Int32 name="moving_average_window" valueReference="103" description="Causal moving average over this many samples (communication steps); -1 (default) = as the method needs: 900 (0.9 s at 1 ms, the thesis&apos;s) for pure anfis with RPY-input networks, off otherwise (the shipped continuous-input networks, anfis_refined, analytic, differential); 0 or 1 = off" causality="parameter" variability="fixed" start="-1"/>
    <Boolean name="initial_from_pose" valueReference="104" description="Differential mode: start from the analytic solution of the initial pose (true) or from initial_q1/initial_q2 (false)" causality="parameter" variability="fixed" start="true"/>
    <Float64 name="initial_q1" valueReference="105" description="Differential mode, initial_from_pose = false: joint angle 1 at the start" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="initial_q2" valueReference="106" description="Differential mode, initial_from_pose = false: joint angle 2 at the start" causality="parameter" variability="fixed" unit="rad" start="0.0"/>
    <Float64 name="feedback_gain" valueReference="107" description="Differential mode: position feedback gain K [1/s] (closed-loop IK); 0 = the thesis&apos;s open-loop method" causality="parameter" variability="fixed" unit="Hz" min="0.0" start="0.0"/>
    <Float64 name="reach_tolerance" valueReference="108" description="Largest residual still reported as reachable: position_residual in m, axis_residual times 0.25 m" causality="parameter" variability="fixed" unit="m" min="1e-12" max="1.0" start="1e-5"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="20" dependencies="1 2 3 4 5 6 7 8 9"/>
    <Output valueReference="21" dependencies="1 2 3 4 5 6 7 8 9"/>
    <Output valueReference="22" dependencies="1 2 3 4 5 6 7 8 9"/>
    <Output valueReference="23" dependencies="1 2 3 4 5 6 7 8 9"/>
    <Output valueReference="24" dependencies="1 2 3 4 5 6 7 8 9"/>
    <Output valueReference="25" dependencies="1 2 3 4 5 6 7 8 9"/>
    <Output valueReference="26" dependencies="1 2 3 4 5 6 7 8 9"/>
    <InitialUnknown valueReference="20"/>
    <InitialUnknown valueReference="21"/>
    <InitialUnknown valueReference="22"/>
    <InitialUnknown valueReference="23"/>
    <InitialUnknown valueReference="24"/>
    <InitialUnknown valueReference="25"/>
    <InitialUnknown valueReference="26"/>
  </ModelStructure>
</fmiModelDescription>
