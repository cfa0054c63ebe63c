<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="RigidArm2" guid="{b7d0e4a2-8c31-4f55-a1e7-2a11d0a2c0de}" description="Rigid planar two-link arm (no link flexibility), torque inputs with deadzone, RK4; variables named q1, q2, qd1, qd2, torque1, torque2." generationTool="ftlm_native/models.py" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="RigidArm2" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="RigidArm2.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit rad="1" s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="torque1" valueReference="0" description="shoulder motor torque command" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="torque2" valueReference="1" description="elbow motor torque command" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="q1" valueReference="2" description="shoulder angle" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="q2" valueReference="3" description="elbow angle (relative to link 1)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="qd1" valueReference="4" description="shoulder angular velocity" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="qd2" valueReference="5" description="elbow angular velocity" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="x_tip" valueReference="6" description="x of the tip of link 2" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="y_tip" valueReference="7" description="y of the tip of link 2" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="inertia1" valueReference="8" description="inertia turning with q1 about joint 1 (hub 1, link 1, elbow masses)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.2768411599999999"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="inertia2" valueReference="9" description="inertia turning with q1 + q2 about joint 2 (hub 2, link 2)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.01601955"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="coupling" valueReference="10" description="l1 * m2 * lc2: amplitude of the cos(q2) inertia coupling" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.022049999999999997"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="friction1" valueReference="11" description="viscous friction on qd1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="4.0"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="friction2" valueReference="12" description="viscous friction on qd2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="1.5"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="length1" valueReference="13" description="length of link 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.35"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="length2" valueReference="14" description="length of link 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="deadband_hi1" valueReference="15" description="upper deadzone breakpoint, joint 1 (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="deadband_lo1" valueReference="16" description="lower deadzone breakpoint, joint 1 (&lt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="-1.0"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="deadband_hi2" valueReference="17" description="upper deadzone breakpoint, joint 2 (&gt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="deadband_lo2" valueReference="18" description="lower deadzone breakpoint, joint 2 (&lt;= 0)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="-1.0"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="q1_start" valueReference="19" description="initial q1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="q2_start" valueReference="20" description="initial q2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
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
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21"/>
      <Unknown index="4" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21"/>
      <Unknown index="5" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21"/>
      <Unknown index="6" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21"/>
      <Unknown index="7" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21"/>
      <Unknown index="8" dependencies="9 10 11 12 13 14 15 16 17 18 19 20 21"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
