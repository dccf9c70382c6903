<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Discarder" instantiationToken="{exocosim-Discarder-fmi3-0001}"
  generationTool="exocosim tests/c-fmus">
  <CoSimulation modelIdentifier="Discarder" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <LogCategories><Category name="logStatusDiscard"/><Category name="logStatusError"/><Category name="logAll"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.05"/>
  <ModelVariables>
    <Float64 name="time" valueReference="1000" causality="independent" variability="continuous" description="simulation time"/>
    <Float64 name="max_step" valueReference="0" causality="parameter" variability="fixed" start="0.1"/>
    <Float64 name="u" valueReference="1" causality="input" variability="continuous" start="1"/>
    <Float64 name="y" valueReference="2" causality="output" variability="continuous" initial="exact" start="0"/>
    <Int32 name="steps" valueReference="3" causality="output" variability="discrete" initial="exact" start="0"/>
    <Float64 name="terminate_at" valueReference="4" causality="parameter" variability="fixed" start="1e9"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies=""/>
    <Output valueReference="3" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
