<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ThermalPlant" guid="{cd1d1b84-9b25-8fe4-8465-f35d6b0c1d43}" description="Thermal plant of the spiking temperature regulator (Rosito et al., eq. 1): dT/dt = alpha (T_amb - T) - gain V_out, integrated exactly over each step" author="The thermoreg developers" version="0.1.0" copyright="Copyright (c) 2026 The thermoreg developers" license="MIT OR Apache-2.0" generationTool="thermoreg fmi2-export 0.1.0" generationDateAndTime="2026-12-15T00:00:00Z" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="ThermalPlant" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="ThermalPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="K/(s.V)"><BaseUnit kg="-1" m="-2" s="2" A="1" K="1"/></Unit>
    <Unit name="K/s"><BaseUnit s="-1" K="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Events handled inside fmi2DoStep (spikes, switchings, profile breakpoints)"/>
    <Category name="logStatusWarning" description="Calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that return fmi2Discard"/>
    <Category name="logStatusError" description="Calls that return fmi2Error (always logged)"/>
    <Category name="logStatusFatal" description="Calls that return fmi2Fatal (always logged)"/>
    <Category name="logAll" description="Every call of the FMI interface"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="V_out" valueReference="0" causality="input" variability="continuous" description="Amplifier output voltage V_out driving the actuator A(V_out) = gain V_out; range [-1000, 1000] V">
      <Real start="0" unit="V"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="T_amb" valueReference="1" causality="input" variability="continuous" description="Ambient temperature T_amb; range (-273.15, 1000] degC">
      <Real start="20" unit="degC"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Plant (core) temperature T">
      <Real unit="degC"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="alpha" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="Heat exchange coefficient alpha with the surroundings; range [1e-6, 1e6] 1/s">
      <Real start="2" unit="1/s"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="gain" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="Actuator gain: A(V_out) = gain V_out; range [-1e6, 1e6] K/(s.V)">
      <Real start="2" unit="K/(s.V)"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="T_start" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Temperature T at the start time; range (-273.15, 1000] degC">
      <Real start="25" unit="degC"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="der(T)" valueReference="6" causality="local" variability="continuous" initial="calculated" description="Model Exchange: dT/dt = alpha (T_amb - T) - gain V_out (eq. 1)">
      <Real unit="K/s" derivative="3"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="7"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="6"/>
      <Unknown index="7"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
