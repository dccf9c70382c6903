<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Gateway" guid="{exocosim-Gateway-0.1.0-2}" description="HIL gateway: EPOS4 drives over CANopen CSP and AksIM-2 encoders over CAN, in place of the simulated joint plant" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Gateway" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000.0"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
      <DisplayUnit name="mN.m" factor="1000.0"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rpm" factor="9.54929658551372"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="bit/s">
      <BaseUnit s="-1"/>
      <DisplayUnit name="kbit/s" factor="0.001"/>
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
    <ScalarVariable name="theta_ctrl_1" valueReference="100" description="Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="gear_angle_1" valueReference="101" description="Gear-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="link_angle_1" valueReference="102" description="Link-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="delta_1" valueReference="103" description="Spring deflection gear - link from the encoders" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="sensed_torque_1" valueReference="104" description="K * delta" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="position_actual_1" valueReference="105" description="Drive position actual 0x6064 as joint angle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="position_actual_increments_1" valueReference="106" description="Drive position actual 0x6064 [inc]" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="velocity_1" valueReference="107" description="Joint velocity from 0x606C (TPDO2, every n-th SYNC)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="current_1" valueReference="108" description="Motor current from 0x6078 (TPDO2)" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="drive_state_1" valueReference="109" description="CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown" causality="output" variability="discrete">
      <Integer min="-1" max="7"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="target_position_1" valueReference="110" description="Target sent to the drive this cycle (after clamping and rate limiting)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="stop_min_1" valueReference="111" description="Lower mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed">
      <Real unit="rad" start="-1.117010721276371"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="stop_max_1" valueReference="112" description="Upper mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.8028514559173916"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="stiffness_1" valueReference="113" description="Spring stiffness K for the sensed torque (default: FSJ45A01..03)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="901.52"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="theta_ctrl_2" valueReference="200" description="Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="gear_angle_2" valueReference="201" description="Gear-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="link_angle_2" valueReference="202" description="Link-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="delta_2" valueReference="203" description="Spring deflection gear - link from the encoders" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="sensed_torque_2" valueReference="204" description="K * delta" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="position_actual_2" valueReference="205" description="Drive position actual 0x6064 as joint angle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="position_actual_increments_2" valueReference="206" description="Drive position actual 0x6064 [inc]" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="velocity_2" valueReference="207" description="Joint velocity from 0x606C (TPDO2, every n-th SYNC)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="current_2" valueReference="208" description="Motor current from 0x6078 (TPDO2)" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="drive_state_2" valueReference="209" description="CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown" causality="output" variability="discrete">
      <Integer min="-1" max="7"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="target_position_2" valueReference="210" description="Target sent to the drive this cycle (after clamping and rate limiting)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="stop_min_2" valueReference="211" description="Lower mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.05235987755982989"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="stop_max_2" valueReference="212" description="Upper mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed">
      <Real unit="rad" start="3.01941960595019"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="stiffness_2" valueReference="213" description="Spring stiffness K for the sensed torque (default: FSJ45A01..03)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="838.02"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="theta_ctrl_3" valueReference="300" description="Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="gear_angle_3" valueReference="301" description="Gear-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="link_angle_3" valueReference="302" description="Link-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="delta_3" valueReference="303" description="Spring deflection gear - link from the encoders" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="sensed_torque_3" valueReference="304" description="K * delta" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="position_actual_3" valueReference="305" description="Drive position actual 0x6064 as joint angle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="position_actual_increments_3" valueReference="306" description="Drive position actual 0x6064 [inc]" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="velocity_3" valueReference="307" description="Joint velocity from 0x606C (TPDO2, every n-th SYNC)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="current_3" valueReference="308" description="Motor current from 0x6078 (TPDO2)" causality="output" variability="continuous">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="drive_state_3" valueReference="309" description="CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown" causality="output" variability="discrete">
      <Integer min="-1" max="7"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="target_position_3" valueReference="310" description="Target sent to the drive this cycle (after clamping and rate limiting)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="stop_min_3" valueReference="311" description="Lower mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed">
      <Real unit="rad" start="-0.8726646259971648"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="stop_max_3" valueReference="312" description="Upper mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed">
      <Real unit="rad" start="2.2689280275926285"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="stiffness_3" valueReference="313" description="Spring stiffness K for the sensed torque (default: FSJ45A01..03)" causality="parameter" variability="fixed">
      <Real unit="N.m/rad" start="950.05"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="enable" valueReference="1" description="Bring the drives to Operation Enabled (target = actual first) and keep them there" causality="input" variability="discrete">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="fault_reset" valueReference="2" description="Rising edge clears the latched fault and resets faulted drives" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="estop" valueReference="3" description="Quick stop of all drives (latches until fault_reset)" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="fault" valueReference="10" description="A fault is latched" causality="output" variability="discrete">
      <Boolean/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="fault_code" valueReference="11" description="Latched fault: EPOS4 EMCY code, or 1 e-stop, 2 TPDO missing, 3 encoder frame missing, 4 heartbeat lost, 5 unexpected boot-up, 6 drive fault, 7 encoder error, 8 spring torque, 9 position mismatch, 10 outside stops, 11 transport" causality="output" variability="discrete">
      <Integer min="0" max="65535"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="fault_text" valueReference="12" description="The latched fault in words" causality="output" variability="discrete">
      <String/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="frames_rx" valueReference="13" description="Frames received in the last cycle" causality="output" variability="discrete">
      <Integer min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="frames_tx" valueReference="14" description="Frames sent in the last cycle" causality="output" variability="discrete">
      <Integer min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="frames_missing" valueReference="15" description="Expected frames not in by the deadline in the last cycle" causality="output" variability="discrete">
      <Integer min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="missed_deadlines" valueReference="16" description="Cycles with missing frames since start" causality="output" variability="discrete">
      <Integer min="0" max="2147483647"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="drive_bus_load" valueReference="17" description="Worst-case load of the drive bus (0..1)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="encoder_bus_load" valueReference="18" description="Worst-case load of the encoder bus (0..1; 0 when shared)" causality="output" variability="continuous">
      <Real/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="drive_transport" valueReference="20" description="Drive bus: udp:GROUP:PORT (python-can udp_multicast), socketcan:can0, slcan:/dev/ttyACM0@1000000" causality="parameter" variability="fixed">
      <String start="udp:239.74.163.2:43113"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="encoder_transport" valueReference="21" description="AksIM-2 bus (empty: the drive bus)" causality="parameter" variability="fixed">
      <String start="udp:239.74.163.2:43114"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="node_ids" valueReference="22" description="CANopen node ids of the drives of joints 1..n, comma-separated" causality="parameter" variability="fixed">
      <String start="1,2,3"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="layout_file" valueReference="23" description="AksIM-2 frame layout (TOML; relative paths in resources/; empty: the built-in default, hw-gateway/encoders.toml)" causality="parameter" variability="fixed">
      <String start=""/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="joints" valueReference="24" description="Number of joints (1..3)" causality="parameter" variability="fixed">
      <Integer min="1" max="3" start="3"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="margin" valueReference="25" description="Targets stay this far inside the stops" causality="parameter" variability="fixed">
      <Real unit="rad" min="0.0" start="0.03490658503988659"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="max_speed" valueReference="26" description="Rate limit of the targets" causality="parameter" variability="fixed">
      <Real unit="rad/s" start="1.5"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="increments_per_rev" valueReference="27" description="Drive increments per joint revolution (EC45: 819200, EC90: 2560000)" causality="parameter" variability="fixed">
      <Real start="819200.0"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="spring_torque_limit" valueReference="28" description="Quick stop above this |K*delta|" causality="parameter" variability="fixed">
      <Real unit="N.m" start="30.0"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="position_mismatch_limit" valueReference="29" description="Quick stop when the drive position and the gear-side encoder differ by more" causality="parameter" variability="fixed">
      <Real unit="rad" start="0.05235987755982989"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="tpdo_missing_cycles" valueReference="30" description="Quick stop when a TPDO is missing for more cycles (1..1000)" causality="parameter" variability="fixed">
      <Integer min="1" max="1000" start="3"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="encoder_missing_cycles" valueReference="31" description="Quick stop when an encoder frame is missing for more cycles (1..1000)" causality="parameter" variability="fixed">
      <Integer min="1" max="1000" start="3"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="drive_bitrate" valueReference="32" description="Drive bus bitrate (bus-load budget; classic CAN 10 kbit/s .. 1 Mbit/s)" causality="parameter" variability="fixed">
      <Real unit="bit/s" min="10000.0" max="1000000.0" start="1000000.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="encoder_bitrate" valueReference="33" description="Encoder bus bitrate (classic CAN 10 kbit/s .. 1 Mbit/s)" causality="parameter" variability="fixed">
      <Real unit="bit/s" min="10000.0" max="1000000.0" start="1000000.0"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="busload_threshold" valueReference="34" description="Refuse to start above this worst-case bus load" causality="parameter" variability="fixed">
      <Real min="0.05" max="1.0" start="0.8"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="rpdo_deadline_ms" valueReference="36" description="RPDO deadline written to the drives&apos; 0x1400:05 [ms] (1..60000): a drive without set-points for longer faults with 0x8250" causality="parameter" variability="fixed">
      <Integer min="1" max="60000" start="20"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="heartbeat_ms" valueReference="37" description="Heartbeat period of the drives (0x1017) and of the gateway (consumed by the drives, 0x1016) [ms] (1..10000); a heartbeat is lost after 3 periods" causality="parameter" variability="fixed">
      <Integer min="1" max="10000" start="20"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="cycle" valueReference="35" description="CANopen cycle = SYNC period = interpolation period; the communication step must equal it" causality="parameter" variability="fixed">
      <Real unit="s" min="0.0001" max="0.1" start="0.001"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies=""/>
      <Unknown index="49" dependencies=""/>
      <Unknown index="50" dependencies=""/>
      <Unknown index="51" dependencies=""/>
      <Unknown index="52" dependencies=""/>
      <Unknown index="53" dependencies=""/>
      <Unknown index="54" dependencies=""/>
      <Unknown index="55" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
