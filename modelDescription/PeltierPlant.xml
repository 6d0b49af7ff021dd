<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PeltierPlant" guid="{489f31cf-d8a6-8db9-21b2-651332ee2ca5}" description="Core mass with a Peltier module and a heat sink (Seebeck, Joule and conduction terms, current driver with a voltage limit), a drop-in replacement for ThermalPlant; integrated exactly over each step" author="The thermoreg developers" version="0.1.0" copyright="Copyright (c) 2026 The thermoreg developers" license="MIT OR Apache-2.0" generationTool="thermoreg fmi2-export 0.1.0" generationDateAndTime="2026-12-15T00:00:00Z" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="PeltierPlant" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="PeltierPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="Ohm"><BaseUnit kg="1" m="2" s="-3" A="-2"/></Unit>
    <Unit name="K/s"><BaseUnit s="-1" K="1"/></Unit>
    <Unit name="V/K"><BaseUnit kg="1" m="2" s="-3" A="-1" K="-1"/></Unit>
    <Unit name="W/K"><BaseUnit kg="1" m="2" s="-3" K="-1"/></Unit>
    <Unit name="J/K"><BaseUnit kg="1" m="2" s="-2" K="-1"/></Unit>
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
    <ScalarVariable name="V_out" valueReference="0" causality="input" variability="continuous" description="Regulator output V_out: the driver makes the module current I = clamp(V_out, -V_max, V_max) / R_el of it; range [-1000, 1000] V">
      <Real start="0" unit="V"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="T_amb" valueReference="1" causality="input" variability="continuous" description="Ambient temperature T_amb; range [-100, 200] degC">
      <Real start="20" unit="degC"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="T" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Core temperature T (the module&apos;s cold side)">
      <Real unit="degC"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="S" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="Seebeck coefficient S of the module, all couples together; range [0, 1] V/K">
      <Real start="0.05" unit="V/K"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="R_pe" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="Electrical resistance R_pe of the module (Joule term R_pe I^2 / 2 on each side); range [0.001, 1000] Ohm">
      <Real start="2" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="K_th" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="Thermal conductance K_th of the module between its plates; range [0, 1000] W/K">
      <Real start="0.5" unit="W/K"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="R_el" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="Transresistance R_el of the current driver: I = clamp(V_out, -V_max, V_max) / R_el; range [0.001, 1e6] Ohm">
      <Real start="2" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="V_max" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="Voltage limit V_max of the driver input; range (0, 1000] V">
      <Real start="12" unit="V"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="C_core" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="Heat capacity C_core of the core; range [0.001, 1e9] J/K">
      <Real start="7.5" unit="J/K"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="alpha_amb" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="Thermal conductance alpha_amb between core and ambient; range [1e-6, 1e6] W/K">
      <Real start="0.5" unit="W/K"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="C_hs" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="Heat capacity C_hs of the heat sink; range [0.001, 1e9] J/K">
      <Real start="20" unit="J/K"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="G_hs" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="Thermal conductance G_hs between heat sink and ambient; range [1e-6, 1e6] W/K">
      <Real start="10" unit="W/K"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="T_start" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="Core temperature T at the start time; range [-100, 200] degC">
      <Real start="25" unit="degC"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="T_hs_start" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="Heat-sink temperature T_hs at the start time; range [-100, 200] degC">
      <Real start="25" unit="degC"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="T_hs" valueReference="14" causality="output" variability="continuous" initial="calculated" description="Heat-sink temperature T_hs (the module&apos;s hot side)">
      <Real unit="degC"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="I" valueReference="15" causality="output" variability="continuous" initial="calculated" description="Module current I = clamp(V_out, -V_max, V_max) / R_el (direct feedthrough of V_out)">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="der(T)" valueReference="16" causality="local" variability="continuous" initial="calculated" description="Model Exchange: dT/dt, the core&apos;s energy balance">
      <Real unit="K/s" derivative="3"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="der(T_hs)" valueReference="17" causality="local" variability="continuous" initial="calculated" description="Model Exchange: dT_hs/dt, the heat sink&apos;s energy balance">
      <Real unit="K/s" derivative="15"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies="1"/>
    </Outputs>
    <Derivatives>
      <Unknown index="17"/>
      <Unknown index="18"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="13"/>
      <Unknown index="15" dependencies="14"/>
      <Unknown index="16" dependencies="1 7 8"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
