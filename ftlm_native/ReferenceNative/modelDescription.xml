<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="ReferenceNative" guid="{27bbd652-c85f-46b8-9814-1b6a9895bbe8}" description="Joint references theta_d, theta_d', theta_d'' with optional input shaping (same operations in the same order as ftlm_controller.reference), native C: needs no Python at load time." generationTool="ftlm_native/models.py" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="ReferenceNative" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="ReferenceNative.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit rad="1" s="-2"/>
    </Unit>
    <Unit name="1"/>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="theta1_ref" valueReference="0" description="reference hub angle, joint 1" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="theta2_ref" valueReference="1" description="reference hub angle, joint 2 (relative to link 1)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="dtheta1_ref" valueReference="2" description="reference velocity, joint 1" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="dtheta2_ref" valueReference="3" description="reference velocity, joint 2" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="ddtheta1_ref" valueReference="4" description="reference acceleration, joint 1" causality="output" variability="continuous">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="ddtheta2_ref" valueReference="5" description="reference acceleration, joint 2" causality="output" variability="continuous">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="waveform_1" valueReference="6" description="waveform: 0 square, 1 step, 2 sine, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="waveform_2" valueReference="7" description="waveform: 0 square, 1 step, 2 sine, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="amplitude_1" valueReference="8" description="amplitude (square: high level above the offset), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.2617993877991494"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="amplitude_2" valueReference="9" description="amplitude (square: high level above the offset), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.17453292519943295"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="period_1" valueReference="10" description="period (square, sine), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="10.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="period_2" valueReference="11" description="period (square, sine), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="10.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="phase_1" valueReference="12" description="delay of the waveform, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="phase_2" valueReference="13" description="delay of the waveform, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="offset_1" valueReference="14" description="offset (square: low level), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="offset_2" valueReference="15" description="offset (square: low level), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="max_velocity_1" valueReference="16" description="velocity limit that sizes the blends (vendor lab value), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="2.35"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="max_velocity_2" valueReference="17" description="velocity limit that sizes the blends (vendor lab value), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="2.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="max_acceleration_1" valueReference="18" description="acceleration limit that sizes the blends (vendor lab value), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s2" start="4.45"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="max_acceleration_2" valueReference="19" description="acceleration limit that sizes the blends (vendor lab value), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s2" start="5.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="transition_time_1" valueReference="20" description="blend duration; 0 derives it from the limits, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="transition_time_2" valueReference="21" description="blend duration; 0 derives it from the limits, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="mode1_shaper_1" valueReference="22" description="input shaper for vibration mode 1: 0 none, 1 ZV, 2 ZVD, 3 EI, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Integer start="2"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="mode1_shaper_2" valueReference="23" description="input shaper for vibration mode 1: 0 none, 1 ZV, 2 ZVD, 3 EI, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Integer start="2"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="mode1_omega_1" valueReference="24" description="natural frequency of mode 1 (default: the default plant's first clamped-hub mode), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="8.291246566906112"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="mode1_omega_2" valueReference="25" description="natural frequency of mode 1 (default: the default plant's first clamped-hub mode), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="8.291246566906112"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="mode1_zeta_1" valueReference="26" description="damping ratio of mode 1, in [0, 1) (default: the default plant's), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.02583208753542066"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="mode1_zeta_2" valueReference="27" description="damping ratio of mode 1, in [0, 1) (default: the default plant's), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.02583208753542066"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="mode2_shaper_1" valueReference="28" description="input shaper for vibration mode 2, cascaded with mode 1's: 0 none, 1 ZV, 2 ZVD, 3 EI, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="mode2_shaper_2" valueReference="29" description="input shaper for vibration mode 2, cascaded with mode 1's: 0 none, 1 ZV, 2 ZVD, 3 EI, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="mode2_omega_1" valueReference="30" description="natural frequency of mode 2 (default: the default plant's second clamped-hub mode), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="18.54620708194977"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="mode2_omega_2" valueReference="31" description="natural frequency of mode 2 (default: the default plant's second clamped-hub mode), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="18.54620708194977"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="mode2_zeta_1" valueReference="32" description="damping ratio of mode 2, in [0, 1) (default: the default plant's), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.2597287714799151"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="mode2_zeta_2" valueReference="33" description="damping ratio of mode 2, in [0, 1) (default: the default plant's), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.2597287714799151"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="ei_tolerance_1" valueReference="34" description="EI shaper: residual vibration at its design mode, fraction in [0, 1), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.05"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="ei_tolerance_2" valueReference="35" description="EI shaper: residual vibration at its design mode, fraction in [0, 1), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.05"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="2" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="3" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="4" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="5" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
      <Unknown index="6" dependencies="7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
