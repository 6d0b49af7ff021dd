<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AmbientProfile" guid="{68817297-ab3d-bf51-be28-c6223aeff2fd}" description="Ambient temperature profile T_amb(t): constant, ramp, steps or table, set by parameters" author="The thermoreg developers" version="0.1.0" copyright="Copyright (c) 2026 The thermoreg developers" license="MIT OR Apache-2.0" generationTool="thermoreg fmi2-export 0.1.0" generationDateAndTime="2026-12-15T00:00:00Z" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="AmbientProfile" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="AmbientProfile" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Events handled inside fmi2DoStep (spikes, switchings, profile breakpoints)"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (always logged)"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal (always logged)"/>
    <Category name="logAll" description="Every call of the FMI interface"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="800" stepSize="0.1"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="T_amb" valueReference="0" causality="output" variability="continuous" initial="calculated" description="Ambient temperature T_amb at the time reached">
      <Real unit="degC"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="mode" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="Profile: 0 constant, 1 ramp, 2 steps, 3 table">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T_start" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="Constant value (mode 0); ramp value up to t_start (mode 1); range (-273.15, 1000] degC">
      <Real start="20" unit="degC"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="T_end" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="Ramp value from t_end on (mode 1); range (-273.15, 1000] degC">
      <Real start="80" unit="degC"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="t_start" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="Ramp start time (mode 1); range [-1e12, 1e12] s">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="t_end" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Ramp end time (mode 1); range [-1e12, 1e12] s">
      <Real start="800" unit="s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="table" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="Points `time:value; time:value; ...` for modes 2 (steps) and 3 (table); times in [-1e12, 1e12] s, values in (-273.15, 1000] degC">
      <String start="0:20"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
