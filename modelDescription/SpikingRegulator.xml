<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="SpikingRegulator" guid="{09fd93df-57e5-a22e-92d0-2d93af60c764}" description="Bio-inspired spiking temperature regulator (Rosito et al.): neurons, buffers, low-pass filter and amplifier, hybrid model A or B, spikes located exactly inside each step" author="The thermoreg developers" version="0.1.0" copyright="Copyright (c) 2026 The thermoreg developers" license="MIT OR Apache-2.0" generationTool="thermoreg fmi2-export 0.1.0" generationDateAndTime="2026-12-15T00:00:00Z" variableNamingConvention="flat" numberOfEventIndicators="8">
  <ModelExchange modelIdentifier="SpikingRegulator" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="SpikingRegulator" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="degC"><BaseUnit K="1" offset="273.15"/></Unit>
    <Unit name="K"><BaseUnit K="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="Ohm"><BaseUnit kg="1" m="2" s="-3" A="-2"/></Unit>
    <Unit name="F"><BaseUnit kg="-1" m="-2" s="4" A="2"/></Unit>
    <Unit name="A/V2"><BaseUnit kg="-2" m="-4" s="6" A="3"/></Unit>
    <Unit name="V/s"><BaseUnit kg="1" m="2" s="-4" A="-1"/></Unit>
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
    <ScalarVariable name="T_core" valueReference="0" causality="input" variability="continuous" description="Core temperature T sensed by neurons 1 (warm) and 2 (cold); range [-55, 150] degC (the circuit&apos;s rated range), outside it fmi2DoStep (Model Exchange: fmi2SetReal) returns fmi2Error">
      <Real start="25" unit="degC"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="T_amb" valueReference="1" causality="input" variability="continuous" description="Ambient temperature T_amb sensed by neurons 3 (warm) and 4 (cold); range [-55, 150] degC (the circuit&apos;s rated range), outside it fmi2DoStep (Model Exchange: fmi2SetReal) returns fmi2Error">
      <Real start="20" unit="degC"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="V_out" valueReference="2" causality="output" variability="continuous" initial="calculated" description="Amplifier output V_out = (1 + R4/R5) V_LP (eq. vout)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="u" valueReference="3" causality="output" variability="continuous" initial="calculated" description="Control signal u = u_fb + K u_ff">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="u_fb" valueReference="4" causality="output" variability="continuous" initial="calculated" description="Feedback control u_fb = V_fb - V_A/2">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="u_ff" valueReference="5" causality="output" variability="continuous" initial="calculated" description="Feedforward control u_ff = V_ff - V_A/2 (0 without feedforward)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="V_fb" valueReference="6" causality="output" variability="continuous" initial="calculated" description="Feedback buffer voltage V_fb">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="V_ff" valueReference="7" causality="output" variability="continuous" initial="calculated" description="Feedforward buffer voltage V_ff">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="V_LP" valueReference="8" causality="output" variability="continuous" initial="calculated" description="Low-pass filter voltage V_LP">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="V1" valueReference="9" causality="output" variability="continuous" initial="calculated" description="Capacitor voltage of neuron 1 (warm, core)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="V2" valueReference="10" causality="output" variability="continuous" initial="calculated" description="Capacitor voltage of neuron 2 (cold, core)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="V3" valueReference="11" causality="output" variability="continuous" initial="calculated" description="Capacitor voltage of neuron 3 (warm, ambient)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="V4" valueReference="12" causality="output" variability="continuous" initial="calculated" description="Capacitor voltage of neuron 4 (cold, ambient)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="f1" valueReference="13" causality="output" variability="discrete" initial="calculated" description="Spike frequency of neuron 1: 1 / last inter-spike interval">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="f2" valueReference="14" causality="output" variability="discrete" initial="calculated" description="Spike frequency of neuron 2">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="f3" valueReference="15" causality="output" variability="discrete" initial="calculated" description="Spike frequency of neuron 3">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="f4" valueReference="16" causality="output" variability="discrete" initial="calculated" description="Spike frequency of neuron 4">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="spikes1" valueReference="17" causality="output" variability="discrete" initial="calculated" description="Number of spikes of neuron 1 so far">
      <Integer/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="spikes2" valueReference="18" causality="output" variability="discrete" initial="calculated" description="Number of spikes of neuron 2 so far">
      <Integer/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="spikes3" valueReference="19" causality="output" variability="discrete" initial="calculated" description="Number of spikes of neuron 3 so far">
      <Integer/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="spikes4" valueReference="20" causality="output" variability="discrete" initial="calculated" description="Number of spikes of neuron 4 so far">
      <Integer/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="R1" valueReference="100" causality="parameter" variability="fixed" initial="exact" description="R1 (Table I); range [0.001, 1e12] Ohm">
      <Real start="39000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="R2" valueReference="101" causality="parameter" variability="fixed" initial="exact" description="R2 (Table I); range [0.001, 1e12] Ohm">
      <Real start="100000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="R3" valueReference="102" causality="parameter" variability="fixed" initial="exact" description="R3 (Table I); range [0.001, 1e12] Ohm">
      <Real start="470000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="R4" valueReference="103" causality="parameter" variability="fixed" initial="exact" description="R4 (Table I): buffers, amplifier gain 1 + R4/R5; range [0.001, 1e12] Ohm">
      <Real start="10000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="R5" valueReference="104" causality="parameter" variability="fixed" initial="exact" description="R5 (Table I): neuron discharge resistor; range [0.001, 1e12] Ohm">
      <Real start="1000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="R6" valueReference="105" causality="parameter" variability="fixed" initial="exact" description="R6 (Table I): used by no equation (DESIGN.md 3.4); range [0.001, 1e12] Ohm">
      <Real start="200000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="R7" valueReference="106" causality="parameter" variability="fixed" initial="exact" description="R7 (Table I); range [0.001, 1e12] Ohm">
      <Real start="82000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="R8" valueReference="107" causality="parameter" variability="fixed" initial="exact" description="R8 (Table I); range [0.001, 1e12] Ohm">
      <Real start="1" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="R9" valueReference="108" causality="parameter" variability="fixed" initial="exact" description="R9 (Table I): low-pass input resistor; range [0.001, 1e12] Ohm">
      <Real start="1000000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="R10" valueReference="109" causality="parameter" variability="fixed" initial="exact" description="R10 (Table I): low-pass leak resistor; range [0.001, 1e12] Ohm">
      <Real start="10000000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="C1" valueReference="110" causality="parameter" variability="fixed" initial="exact" description="Capacitance of neuron 1 (Table I); range [1e-15, 10] F">
      <Real start="4.7e-8" unit="F"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="C2" valueReference="111" causality="parameter" variability="fixed" initial="exact" description="Capacitance of neuron 2 (Table I); range [1e-15, 10] F">
      <Real start="4.7e-8" unit="F"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="C3" valueReference="112" causality="parameter" variability="fixed" initial="exact" description="Capacitance of neuron 3 (= C1, paper IV-B); range [1e-15, 10] F">
      <Real start="4.7e-8" unit="F"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="C4" valueReference="113" causality="parameter" variability="fixed" initial="exact" description="Capacitance of neuron 4 (= C2, paper IV-B); range [1e-15, 10] F">
      <Real start="4.7e-8" unit="F"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="C_fb" valueReference="114" causality="parameter" variability="fixed" initial="exact" description="Feedback buffer capacitance; range [1e-15, 10] F">
      <Real start="4.7e-8" unit="F"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="C_ff" valueReference="115" causality="parameter" variability="fixed" initial="exact" description="Feedforward buffer capacitance; range [1e-15, 10] F">
      <Real start="4.7e-8" unit="F"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="C_LP" valueReference="116" causality="parameter" variability="fixed" initial="exact" description="Low-pass filter capacitance; range [1e-15, 10] F">
      <Real start="4.7e-7" unit="F"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="Vcc" valueReference="117" causality="parameter" variability="fixed" initial="exact" description="Supply voltage, also the MOSFET source voltage V_S; range (0, 20] V (the Si7137DP is a 20 V part)">
      <Real start="10" unit="V"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="V_A" valueReference="118" causality="parameter" variability="fixed" initial="exact" description="Buffer upper limit; neutral position V_A/2; range (0, 20] V">
      <Real start="2" unit="V"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="V_B" valueReference="119" causality="parameter" variability="fixed" initial="exact" description="V_B of Table I: used by no equation (DESIGN.md 3.4); range [-20, 20] V">
      <Real start="1" unit="V"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="V_on" valueReference="120" causality="parameter" variability="fixed" initial="exact" description="Neuron output switch turns on at V_i &gt;= V_on; range (0, 20] V">
      <Real start="7.4" unit="V"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="V_off" valueReference="121" causality="parameter" variability="fixed" initial="exact" description="Neuron output switch turns off at V_i &lt;= V_off; range (0, 20] V, below V_on">
      <Real start="1" unit="V"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="Kp" valueReference="122" causality="parameter" variability="fixed" initial="exact" description="MOSFET transconductance (eq. ifet); range (0, 1e30] A/V2">
      <Real start="5e-6" unit="A/V2"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="V_th" valueReference="123" causality="parameter" variability="fixed" initial="exact" description="MOSFET threshold voltage (eq. ifet); range [-20, 20] V">
      <Real start="0.7" unit="V"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="V_switch" valueReference="124" causality="parameter" variability="fixed" initial="exact" description="Buffer input-switch threshold, below V_off (the paper&apos;s second V_th, DESIGN.md 3.3); range (0, 20] V">
      <Real start="0.7" unit="V"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="R25" valueReference="125" causality="parameter" variability="fixed" initial="exact" description="Thermistor resistance at T_ref (NTCLE100E3 470 kOhm part, DESIGN.md 3.1); range [0.001, 1e12] Ohm">
      <Real start="470000" unit="Ohm"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="B" valueReference="126" causality="parameter" variability="fixed" initial="exact" description="Thermistor beta constant B25/85; range [100, 100000] K">
      <Real start="4570" unit="K"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="T_ref" valueReference="127" causality="parameter" variability="fixed" initial="exact" description="Thermistor reference temperature; range [-55, 150] degC">
      <Real start="25" unit="degC"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="K" valueReference="128" causality="parameter" variability="tunable" initial="exact" description="Feedforward gain K in u = u_fb + K u_ff (tunable; the paper&apos;s tuned value is 0.9); range [-100, 100]">
      <Real start="0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="feedforward" valueReference="129" causality="parameter" variability="fixed" initial="exact" description="Whether the ambient neurons 3, 4 and the feedforward buffer are present">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="model" valueReference="130" causality="parameter" variability="fixed" initial="exact" description="Hybrid model: 0 = model A (continuous discharges), 1 = model B (instantaneous spikes)">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="der(V1)" valueReference="200" causality="local" variability="continuous" initial="calculated" description="dV1/dt (eq. neuron)">
      <Real unit="V/s" derivative="10"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="der(V2)" valueReference="201" causality="local" variability="continuous" initial="calculated" description="dV2/dt (eq. neuron)">
      <Real unit="V/s" derivative="11"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="der(V3)" valueReference="202" causality="local" variability="continuous" initial="calculated" description="dV3/dt (eq. neuron)">
      <Real unit="V/s" derivative="12"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="der(V4)" valueReference="203" causality="local" variability="continuous" initial="calculated" description="dV4/dt (eq. neuron)">
      <Real unit="V/s" derivative="13"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="der(V_fb)" valueReference="204" causality="local" variability="continuous" initial="calculated" description="dV_fb/dt (eq. bufferfb)">
      <Real unit="V/s" derivative="7"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="der(V_ff)" valueReference="205" causality="local" variability="continuous" initial="calculated" description="dV_ff/dt (eq. bufferff)">
      <Real unit="V/s" derivative="8"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="der(V_LP)" valueReference="206" causality="local" variability="continuous" initial="calculated" description="dV_LP/dt = (u - V_LP)/(C_LP R9) - V_LP/(C_LP R10)">
      <Real unit="V/s" derivative="9"/>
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
      <Unknown index="13" dependencies=""/>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="53" dependencies="1 10"/>
      <Unknown index="54" dependencies="1 11"/>
      <Unknown index="55" dependencies="2 12"/>
      <Unknown index="56" dependencies="2 13"/>
      <Unknown index="57" dependencies="7"/>
      <Unknown index="58" dependencies="8"/>
      <Unknown index="59" dependencies="7 8 9"/>
    </Derivatives>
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
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
      <Unknown index="55"/>
      <Unknown index="56"/>
      <Unknown index="57"/>
      <Unknown index="58"/>
      <Unknown index="59"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
