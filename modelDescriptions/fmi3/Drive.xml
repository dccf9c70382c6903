<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Drive" instantiationToken="{exocosim-Drive-0.1.0-1}" description="Maxon EPOS4 in Cyclic Synchronous Position mode: cascaded position/velocity loop, current limit, latched following-error fault" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Drive" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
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
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="A.s/rad">
      <BaseUnit s="1" A="1" rad="-1"/>
    </Unit>
    <Unit name="A/rad">
      <BaseUnit A="1" rad="-1"/>
    </Unit>
    <Unit name="A.s2/rad">
      <BaseUnit s="2" A="1" rad="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="DriveMotor" description="Motor behind the drive: increments per revolution and default gains">
      <Item name="EC45flat" value="1" description="EC 45 flat + CSD-17-2A-100: 819200 increments/rev"/>
      <Item name="EC90flat" value="2" description="EC 90 flat + CSD-17-2A-100: 2560000 increments/rev"/>
    </EnumerationType>
    <EnumerationType name="DriveJoint" description="Mechanical stops of the joint (zero of the increments = lower stop)">
      <Item name="custom" value="1" description="lower_stop / upper_stop as set"/>
      <Item name="spherical_1" value="2" description="3-dof joint 1: -64 .. 46 deg (Table 2.14)"/>
      <Item name="spherical_2" value="3" description="3-dof joint 2: 3 .. 173 deg (Table 2.14)"/>
      <Item name="spherical_3" value="4" description="3-dof joint 3: -50 .. 130 deg (Table 2.14)"/>
      <Item name="bench_1" value="5" description="2-dof test bench joint 1: -15 .. 15 deg (Table 2.12)"/>
      <Item name="bench_2" value="6" description="2-dof test bench joint 2: -30 .. 5 deg (Table 2.12)"/>
    </EnumerationType>
    <EnumerationType name="TargetSource" description="Which target input the drive follows">
      <Item name="position" value="1" description="target_position [rad]"/>
      <Item name="increments" value="2" description="target_increments from the lower stop"/>
    </EnumerationType>
    <EnumerationType name="ControllerStructure" description="EPOS4 position controller structure">
      <Item name="cascaded" value="1" description="position PI + velocity PI with feed-forward"/>
      <Item name="pid" value="2" description="single position PID producing the current"/>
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
    <Float64 name="target_position" valueReference="1" description="Position target, joint side (target_source = position)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Int32 name="target_increments" valueReference="2" description="Position target in increments from the lower stop (target_source = increments)" causality="input" variability="discrete" start="0"/>
    <Float64 name="motor_angle" valueReference="3" description="Motor shaft angle (Motor.angle)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="motor_speed" valueReference="4" description="Motor shaft speed (Motor.speed)" causality="input" variability="continuous" unit="rad/s" start="0.0"/>
    <Boolean name="enable" valueReference="5" description="Operation enabled; false: zero current and cleared integrators" causality="input" variability="discrete" start="true"/>
    <Boolean name="fault_reset" valueReference="6" description="Rising edge: clear the latched fault if the following error is inside the window" causality="input" variability="discrete" start="false"/>
    <Float64 name="current_command" valueReference="10" description="Current command to the motor (0 while faulted or disabled)" causality="output" variability="continuous" unit="A"/>
    <Float64 name="position_actual" valueReference="11" description="Position actual value, joint side (motor encoder / ratio)" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="position_actual_increments" valueReference="12" description="Position actual value in increments from the lower stop" causality="output" variability="discrete"/>
    <Float64 name="following_error" valueReference="13" description="Limited target minus position actual" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="velocity_demand" valueReference="14" description="Velocity demand of the position loop, joint side" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="limited_target" valueReference="15" description="Target after saturation into the stops" causality="output" variability="continuous" unit="rad"/>
    <Boolean name="fault" valueReference="16" description="Latched following-error fault" causality="output" variability="discrete"/>
    <Boolean name="current_limited" valueReference="17" description="The current command is at current_limit" causality="output" variability="discrete"/>
    <Boolean name="target_limited" valueReference="18" description="The target was outside the stops and was saturated" causality="output" variability="discrete"/>
    <Enumeration name="motor" valueReference="100" description="Motor: increments per revolution and default gains" causality="parameter" variability="fixed" declaredType="DriveMotor" start="1"/>
    <Enumeration name="joint" valueReference="101" description="Joint whose stops set the zero and the software limits" causality="parameter" variability="fixed" declaredType="DriveJoint" start="2"/>
    <Enumeration name="target_source" valueReference="102" description="Follow target_position (rad) or target_increments" causality="parameter" variability="fixed" declaredType="TargetSource" start="1"/>
    <Enumeration name="structure" valueReference="103" description="Position controller structure" causality="parameter" variability="fixed" declaredType="ControllerStructure" start="1"/>
    <Float64 name="lower_stop" valueReference="104" description="Lower mechanical stop: increment zero and lower software limit (default: the joint&apos;s)" causality="parameter" variability="fixed" unit="rad" start="-1.117010721276371"/>
    <Float64 name="upper_stop" valueReference="105" description="Upper mechanical stop: upper software limit (default: the joint&apos;s)" causality="parameter" variability="fixed" unit="rad" start="0.8028514559173916"/>
    <Float64 name="position_kp" valueReference="110" description="Position P gain [1/s] (cascaded) or PID Kp [A/rad]; default 6 (both motors)" causality="parameter" variability="fixed" start="6.0"/>
    <Float64 name="position_ki" valueReference="111" description="Position I gain [1/s2] (cascaded) or PID Ki [A/(rad.s)]; default 0" causality="parameter" variability="fixed" start="0.0"/>
    <Float64 name="position_kd" valueReference="112" description="PID derivative gain [A.s/rad] (structure = pid only); default 0" causality="parameter" variability="fixed" unit="A.s/rad" start="0.0"/>
    <Float64 name="velocity_kp" valueReference="113" description="Velocity P gain [A.s/rad] (joint side); default EC45 32, EC90 64" causality="parameter" variability="fixed" unit="A.s/rad" start="32.0"/>
    <Float64 name="velocity_ki" valueReference="114" description="Velocity I gain [A/rad] (joint side); default EC45 192, EC90 384" causality="parameter" variability="fixed" unit="A/rad" start="192.0"/>
    <Float64 name="velocity_feedforward" valueReference="115" description="Velocity feed-forward factor (1 = target rate)" causality="parameter" variability="fixed" start="1.0"/>
    <Float64 name="acceleration_feedforward" valueReference="116" description="Acceleration feed-forward [A.s2/rad]; default 0" causality="parameter" variability="fixed" unit="A.s2/rad" start="0.0"/>
    <Float64 name="current_limit" valueReference="117" description="Output current limit; default twice the motor&apos;s nominal current (EC45 8 A, EC90 12 A)" causality="parameter" variability="fixed" unit="A" start="8.0"/>
    <Float64 name="following_error_window" valueReference="118" description="Following error window (EPOS4 0x6065); default 5 deg" causality="parameter" variability="fixed" unit="rad" start="0.08726646259971647"/>
    <Float64 name="increments_per_revolution" valueReference="119" description="Output-side increments per revolution (EC45 819200, EC90 2560000)" causality="parameter" variability="fixed" start="819200.0"/>
    <Float64 name="gear_ratio" valueReference="120" description="Motor turns per joint turn (CSD-17-2A-100: 100)" causality="parameter" variability="fixed" start="100.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="1 2 3 4 5"/>
    <Output valueReference="11" dependencies="3"/>
    <Output valueReference="12" dependencies="3"/>
    <Output valueReference="13" dependencies="1 2 3"/>
    <Output valueReference="14" dependencies="1 2 3"/>
    <Output valueReference="15" dependencies="1 2"/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies="1 2 3 4 5"/>
    <Output valueReference="18" dependencies="1 2"/>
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
