<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PSFControllerNative" guid="{8a41f0d7-2c6b-4e93-9f15-b7d3a0e6c0de}" description="PSF baseline of the paper (eq. 73), native C: the same variables as PSFController and the same floats as ftlm_controller; needs no Python at load time." generationTool="ftlm_native/models.py" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PSFControllerNative" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="PSFControllerNative.c"/>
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
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="1"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="theta1" valueReference="0" description="measured hub angle, joint 1" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="theta2" valueReference="1" description="measured hub angle, joint 2 (relative to link 1)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="dtheta1" valueReference="2" description="measured hub velocity, joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="dtheta2" valueReference="3" description="measured hub velocity, joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="alpha1" valueReference="4" description="measured deflection, link 1 (not used by the paper's law)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="alpha2" valueReference="5" description="measured deflection, link 2 (not used by the paper's law)" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="dalpha1" valueReference="6" description="measured deflection rate, link 1 (not used by the paper's law)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="dalpha2" valueReference="7" description="measured deflection rate, link 2 (not used by the paper's law)" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="theta1_ref" valueReference="8" description="reference angle, joint 1" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="theta2_ref" valueReference="9" description="reference angle, joint 2" causality="input" variability="continuous">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="dtheta1_ref" valueReference="10" description="reference velocity, joint 1" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="dtheta2_ref" valueReference="11" description="reference velocity, joint 2" causality="input" variability="continuous">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="ddtheta1_ref" valueReference="12" description="reference acceleration, joint 1" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="ddtheta2_ref" valueReference="13" description="reference acceleration, joint 2" causality="input" variability="continuous">
      <Real unit="rad/s2" start="0.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="tau1" valueReference="14" description="commanded joint 1 torque, held over the next step" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="tau2" valueReference="15" description="commanded joint 2 torque, held over the next step" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="f1_1" valueReference="16" description="tracking error theta1 - theta1_ref (variant 1: y1 - theta1_ref)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="f1_2" valueReference="17" description="tracking error theta2 - theta2_ref (variant 1: y2 - theta2_ref)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="K1_1" valueReference="18" description="position gain, joint 1 (eq. 73; default paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" start="50.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="K1_2" valueReference="19" description="position gain, joint 2 (eq. 73; default paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" start="100.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="K2_1" valueReference="20" description="velocity gain, joint 1 (eq. 73; default paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.8"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="K2_2" valueReference="21" description="velocity gain, joint 2 (eq. 73; default paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.5"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="variant" valueReference="22" description="0 = eq. 73 as written (hub angles); 1 = eq. 73 on the composite output theta + beta alpha (ftlm_controller.variants.make_psf)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="beta_1" valueReference="23" description="variant 1: deflection weight in the tracked output theta + beta alpha, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="beta_2" valueReference="24" description="variant 1: deflection weight in the tracked output theta + beta alpha, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="gamma_1" valueReference="25" description="variant 1: extra deflection-rate weight in the fed rate, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="gamma_2" valueReference="26" description="variant 1: extra deflection-rate weight in the fed rate, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 19 20 21 22 23 24 25 26 27" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 19 20 21 22 23 24 25 26 27" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 19 20 21 22 23 24 25 26 27" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 19 20 21 22 23 24 25 26 27" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
