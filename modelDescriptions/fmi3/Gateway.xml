<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Gateway" instantiationToken="{exocosim-Gateway-0.1.0-2}" description="HIL gateway: EPOS4 drives over CANopen CSP and AksIM-2 encoders over CAN, in place of the simulated joint plant" generationTool="exocosim fmu-export 0.1.0" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Gateway" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" canBeInstantiatedOnlyOncePerProcess="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" hasEventMode="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false" maxOutputDerivativeOrder="0"/>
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
    <Float64 name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="theta_ctrl_1" valueReference="100" description="Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="gear_angle_1" valueReference="101" description="Gear-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="link_angle_1" valueReference="102" description="Link-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="delta_1" valueReference="103" description="Spring deflection gear - link from the encoders" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="sensed_torque_1" valueReference="104" description="K * delta" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="position_actual_1" valueReference="105" description="Drive position actual 0x6064 as joint angle" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="position_actual_increments_1" valueReference="106" description="Drive position actual 0x6064 [inc]" causality="output" variability="discrete"/>
    <Float64 name="velocity_1" valueReference="107" description="Joint velocity from 0x606C (TPDO2, every n-th SYNC)" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="current_1" valueReference="108" description="Motor current from 0x6078 (TPDO2)" causality="output" variability="continuous" unit="A"/>
    <Int32 name="drive_state_1" valueReference="109" description="CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown" causality="output" variability="discrete" min="-1" max="7"/>
    <Float64 name="target_position_1" valueReference="110" description="Target sent to the drive this cycle (after clamping and rate limiting)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="stop_min_1" valueReference="111" description="Lower mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed" unit="rad" start="-1.117010721276371"/>
    <Float64 name="stop_max_1" valueReference="112" description="Upper mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed" unit="rad" start="0.8028514559173916"/>
    <Float64 name="stiffness_1" valueReference="113" description="Spring stiffness K for the sensed torque (default: FSJ45A01..03)" causality="parameter" variability="fixed" unit="N.m/rad" start="901.52"/>
    <Float64 name="theta_ctrl_2" valueReference="200" description="Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="gear_angle_2" valueReference="201" description="Gear-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="link_angle_2" valueReference="202" description="Link-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="delta_2" valueReference="203" description="Spring deflection gear - link from the encoders" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="sensed_torque_2" valueReference="204" description="K * delta" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="position_actual_2" valueReference="205" description="Drive position actual 0x6064 as joint angle" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="position_actual_increments_2" valueReference="206" description="Drive position actual 0x6064 [inc]" causality="output" variability="discrete"/>
    <Float64 name="velocity_2" valueReference="207" description="Joint velocity from 0x606C (TPDO2, every n-th SYNC)" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="current_2" valueReference="208" description="Motor current from 0x6078 (TPDO2)" causality="output" variability="continuous" unit="A"/>
    <Int32 name="drive_state_2" valueReference="209" description="CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown" causality="output" variability="discrete" min="-1" max="7"/>
    <Float64 name="target_position_2" valueReference="210" description="Target sent to the drive this cycle (after clamping and rate limiting)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="stop_min_2" valueReference="211" description="Lower mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed" unit="rad" start="0.05235987755982989"/>
    <Float64 name="stop_max_2" valueReference="212" description="Upper mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed" unit="rad" start="3.01941960595019"/>
    <Float64 name="stiffness_2" valueReference="213" description="Spring stiffness K for the sensed torque (default: FSJ45A01..03)" causality="parameter" variability="fixed" unit="N.m/rad" start="838.02"/>
    <Float64 name="theta_ctrl_3" valueReference="300" description="Joint position command theta_ctrl (clamped to the stops minus margin and rate-limited before it goes on the wire)" causality="input" variability="continuous" unit="rad" start="0.0"/>
    <Float64 name="gear_angle_3" valueReference="301" description="Gear-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="link_angle_3" valueReference="302" description="Link-side AksIM-2 angle (wrapped to [-pi, pi))" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="delta_3" valueReference="303" description="Spring deflection gear - link from the encoders" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="sensed_torque_3" valueReference="304" description="K * delta" causality="output" variability="continuous" unit="N.m"/>
    <Float64 name="position_actual_3" valueReference="305" description="Drive position actual 0x6064 as joint angle" causality="output" variability="continuous" unit="rad"/>
    <Int32 name="position_actual_increments_3" valueReference="306" description="Drive position actual 0x6064 [inc]" causality="output" variability="discrete"/>
    <Float64 name="velocity_3" valueReference="307" description="Joint velocity from 0x606C (TPDO2, every n-th SYNC)" causality="output" variability="continuous" unit="rad/s"/>
    <Float64 name="current_3" valueReference="308" description="Motor current from 0x6078 (TPDO2)" causality="output" variability="continuous" unit="A"/>
    <Int32 name="drive_state_3" valueReference="309" description="CiA 402 state: 0 not ready, 1 switch on disabled, 2 ready to switch on, 3 switched on, 4 operation enabled, 5 quick stop active, 6 fault reaction active, 7 fault, -1 unknown" causality="output" variability="discrete" min="-1" max="7"/>
    <Float64 name="target_position_3" valueReference="310" description="Target sent to the drive this cycle (after clamping and rate limiting)" causality="output" variability="continuous" unit="rad"/>
    <Float64 name="stop_min_3" valueReference="311" description="Lower mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed" unit="rad" start="-0.8726646259971648"/>
    <Float64 name="stop_max_3" valueReference="312" description="Upper mechanical stop (default: Table 2.14)" causality="parameter" variability="fixed" unit="rad" start="2.2689280275926285"/>
    <Float64 name="stiffness_3" valueReference="313" description="Spring stiffness K for the sensed torque (default: FSJ45A01..03)" causality="parameter" variability="fixed" unit="N.m/rad" start="950.05"/>
    <Boolean name="enable" valueReference="1" description="Bring the drives to Operation Enabled (target = actual first) and keep them there" causality="input" variability="discrete" start="true"/>
    <Boolean name="fault_reset" valueReference="2" description="Rising edge clears the latched fault and resets faulted drives" causality="input" variability="discrete" start="false"/>
    <Boolean name="estop" valueReference="3" description="Quick stop of all drives (latches until fault_reset)" causality="input" variability="discrete" start="false"/>
    <Boolean name="fault" valueReference="10" description="A fault is latched" causality="output" variability="discrete"/>
    <Int32 name="fault_code" valueReference="11" description="Latched fault: EPOS4 EMCY code, or 1 e-stop, 2 TPDO missing, 3 encoder frame missing, 4 heartbeat lost, 5 unexpected boot-up, 6 drive fault, 7 encoder error, 8 spring torque, 9 position mismatch, 10 outside stops, 11 transport" causality="output" variability="discrete" min="0" max="65535"/>
    <String name="fault_text" valueReference="12" description="The latched fault in words" causality="output" variability="discrete"/>
    <Int32 name="frames_rx" valueReference="13" description="Frames received in the last cycle" causality="output" variability="discrete" min="0" max="2147483647"/>
    <Int32 name="frames_tx" valueReference="14" description="Frames sent in the last cycle" causality="output" variability="discrete" min="0" max="2147483647"/>
    <Int32 name="frames_missing" valueReference="15" description="Expected frames not in by the deadline in the last cycle" causality="output" variability="discrete" min="0" max="2147483647"/>
    <Int32 name="missed_deadlines" valueReference="16" description="Cycles with missing frames since start" causality="output" variability="discrete" min="0" max="2147483647"/>
    <Float64 name="drive_bus_load" valueReference="17" description="Worst-case load of the drive bus (0..1)" causality="output" variability="continuous"/>
    <Float64 name="encoder_bus_load" valueReference="18" description="Worst-case load of the encoder bus (0..1; 0 when shared)" causality="output" variability="continuous"/>
    <String name="drive_transport" valueReference="20" description="Drive bus: udp:GROUP:PORT (python-can udp_multicast), socketcan:can0, slcan:/dev/ttyACM0@1000000" causality="parameter" variability="fixed">
      <Start value="udp:239.74.163.2:43113"/>
    </String>
    <String name="encoder_transport" valueReference="21" description="AksIM-2 bus (empty: the drive bus)" causality="parameter" variability="fixed">
      <Start value="udp:239.74.163.2:43114"/>
    </String>
    <String name="node_ids" valueReference="22" description="CANopen node ids of the drives of joints 1..n, comma-separated" causality="parameter" variability="fixed">
      <Start value="1,2,3"/>
    </String>
    <String name="layout_file" valueReference="23" description="AksIM-2 frame layout (TOML; relative paths in resources/; empty: the built-in default, hw-gateway/encoders.toml)" causality="parameter" variability="fixed">
      <Start value=""/>
    </String>
    <Int32 name="joints" valueReference="24" description="Number of joints (1..3)" causality="parameter" variability="fixed" min="1" max="3" start="3"/>
    <Float64 name="margin" valueReference="25" description="Targets stay this far inside the stops" causality="parameter" variability="fixed" unit="rad" min="0.0" start="0.03490658503988659"/>
    <Float64 name="max_speed" valueReference="26" description="Rate limit of the targets" causality="parameter" variability="fixed" unit="rad/s" start="1.5"/>
    <Float64 name="increments_per_rev" valueReference="27" description="Drive increments per joint revolution (EC45: 819200, EC90: 2560000)" causality="parameter" variability="fixed" start="819200.0"/>
    <Float64 name="spring_torque_limit" valueReference="28" description="Quick stop above this |K*delta|" causality="parameter" variability="fixed" unit="N.m" start="30.0"/>
    <Float64 name="position_mismatch_limit" valueReference="29" description="Quick stop when the drive position and the gear-side encoder differ by more" causality="parameter" variability="fixed" unit="rad" start="0.05235987755982989"/>
    <Int32 name="tpdo_missing_cycles" valueReference="30" description="Quick stop when a TPDO is missing for more cycles (1..1000)" causality="parameter" variability="fixed" min="1" max="1000" start="3"/>
    <Int32 name="encoder_missing_cycles" valueReference="31" description="Quick stop when an encoder frame is missing for more cycles (1..1000)" causality="parameter" variability="fixed" min="1" max="1000" start="3"/>
    <Float64 name="drive_bitrate" valueReference="32" description="Drive bus bitrate (bus-load budget; classic CAN 10 kbit/s .. 1 Mbit/s)" causality="parameter" variability="fixed" unit="bit/s" min="10000.0" max="1000000.0" start="1000000.0"/>
    <Float64 name="encoder_bitrate" valueReference="33" description="Encoder bus bitrate (classic CAN 10 kbit/s .. 1 Mbit/s)" causality="parameter" variability="fixed" unit="bit/s" min="10000.0" max="1000000.0" start="1000000.0"/>
    <Float64 name="busload_threshold" valueReference="34" description="Refuse to start above this worst-case bus load" causality="parameter" variability="fixed" min="0.05" max="1.0" start="0.8"/>
    <Int32 name="rpdo_deadline_ms" valueReference="36" description="RPDO deadline written to the drives&apos; 0x1400:05 [ms] (1..60000): a drive without set-points for longer faults with 0x8250" causality="parameter" variability="fixed" min="1" max="60000" start="20"/>
    <Int32 name="heartbeat_ms" valueReference="37" description="Heartbeat period of the drives (0x1017) and of the gateway (consumed by the drives, 0x1016) [ms] (1..10000); a heartbeat is lost after 3 periods" causality="parameter" variability="fixed" min="1" max="10000" start="20"/>
    <Float64 name="cycle" valueReference="35" description="CANopen cycle = SYNC period = interpolation period; the communication step must equal it" causality="parameter" variability="fixed" unit="s" min="0.0001" max="0.1" start="0.001"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="101" dependencies=""/>
    <Output valueReference="102" dependencies=""/>
    <Output valueReference="103" dependencies=""/>
    <Output valueReference="104" dependencies=""/>
    <Output valueReference="105" dependencies=""/>
    <Output valueReference="106" dependencies=""/>
    <Output valueReference="107" dependencies=""/>
    <Output valueReference="108" dependencies=""/>
    <Output valueReference="109" dependencies=""/>
    <Output valueReference="110" dependencies=""/>
    <Output valueReference="201" dependencies=""/>
    <Output valueReference="202" dependencies=""/>
    <Output valueReference="203" dependencies=""/>
    <Output valueReference="204" dependencies=""/>
    <Output valueReference="205" dependencies=""/>
    <Output valueReference="206" dependencies=""/>
    <Output valueReference="207" dependencies=""/>
    <Output valueReference="208" dependencies=""/>
    <Output valueReference="209" dependencies=""/>
    <Output valueReference="210" dependencies=""/>
    <Output valueReference="301" dependencies=""/>
    <Output valueReference="302" dependencies=""/>
    <Output valueReference="303" dependencies=""/>
    <Output valueReference="304" dependencies=""/>
    <Output valueReference="305" dependencies=""/>
    <Output valueReference="306" dependencies=""/>
    <Output valueReference="307" dependencies=""/>
    <Output valueReference="308" dependencies=""/>
    <Output valueReference="309" dependencies=""/>
    <Output valueReference="310" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies=""/>
    <Output valueReference="18" dependencies=""/>
    <InitialUnknown valueReference="101"/>
    <InitialUnknown valueReference="102"/>
    <InitialUnknown valueReference="103"/>
    <InitialUnknown valueReference="104"/>
    <InitialUnknown valueReference="105"/>
    <InitialUnknown valueReference="106"/>
    <InitialUnknown valueReference="107"/>
    <InitialUnknown valueReference="108"/>
    <InitialUnknown valueReference="109"/>
    <InitialUnknown valueReference="110"/>
    <InitialUnknown valueReference="201"/>
    <InitialUnknown valueReference="202"/>
    <InitialUnknown valueReference="203"/>
    <InitialUnknown valueReference="204"/>
    <InitialUnknown valueReference="205"/>
    <InitialUnknown valueReference="206"/>
    <InitialUnknown valueReference="207"/>
    <InitialUnknown valueReference="208"/>
    <InitialUnknown valueReference="209"/>
    <InitialUnknown valueReference="210"/>
    <InitialUnknown valueReference="301"/>
    <InitialUnknown valueReference="302"/>
    <InitialUnknown valueReference="303"/>
    <InitialUnknown valueReference="304"/>
    <InitialUnknown valueReference="305"/>
    <InitialUnknown valueReference="306"/>
    <InitialUnknown valueReference="307"/>
    <InitialUnknown valueReference="308"/>
    <InitialUnknown valueReference="309"/>
    <InitialUnknown valueReference="310"/>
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
