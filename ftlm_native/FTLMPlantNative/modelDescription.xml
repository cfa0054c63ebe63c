<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FTLMPlantNative" guid="{27cd163f-6245-41b2-b581-7765890dbccf}" description="Flexible two-link manipulator (same equations, RK4 and operation order as ftlm_plant), native C: needs no Python at load time. Co-simulation and Model Exchange (the same accelerations, deadzone and saturation; the sampled sensor models in co-simulation only)." generationTool="ftlm_native/models.py" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="FTLMPlantNative" completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="FTLMPlantNative.c"/>
    </SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="FTLMPlantNative" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="FTLMPlantNative.c"/>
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
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m/rad">
      <BaseUnit kg="1" m="2" s="-2" rad="-1"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="1"/>
    <Unit name="rad/s2">
      <BaseUnit rad="1" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="20.0" stepSize="0.001"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="tau1" valueReference="0" description="commanded joint 1 torque, before the deadzone" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="tau2" valueReference="1" description="commanded joint 2 torque, before the deadzone" causality="input" variability="continuous">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="theta1" valueReference="2" description="measured hub angle of motor 1 (sensor models of ftlm_plant.sensors; = theta1_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="theta2" valueReference="3" description="measured hub angle of motor 2, relative to the tip of link 1 (sensor models of ftlm_plant.sensors; = theta2_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="dtheta1" valueReference="4" description="measured hub angular velocity of motor 1 (sensor models of ftlm_plant.sensors; = dtheta1_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="dtheta2" valueReference="5" description="measured hub angular velocity of motor 2 (relative) (sensor models of ftlm_plant.sensors; = dtheta2_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="alpha1" valueReference="6" description="measured deflection of link 1 with respect to hub 1 (sensor models of ftlm_plant.sensors; = alpha1_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="alpha2" valueReference="7" description="measured deflection of link 2 with respect to hub 2 (sensor models of ftlm_plant.sensors; = alpha2_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="dalpha1" valueReference="8" description="measured deflection rate of link 1 (sensor models of ftlm_plant.sensors; = dalpha1_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="dalpha2" valueReference="9" description="measured deflection rate of link 2 (sensor models of ftlm_plant.sensors; = dalpha2_true when they are off)" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="tau1_applied" valueReference="10" description="joint 1 torque after saturation and deadzone (held over the last step); in Model Exchange, of the current tau1" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="tau2_applied" valueReference="11" description="joint 2 torque after saturation and deadzone (held over the last step); in Model Exchange, of the current tau2" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="tip_x" valueReference="12" description="x of the tip of link 2 in the base frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="tip_y" valueReference="13" description="y of the tip of link 2 in the base frame" causality="output" variability="continuous">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="theta1_true" valueReference="14" description="true hub angle of motor 1 (plant state)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="theta2_true" valueReference="15" description="true hub angle of motor 2, relative to the tip of link 1 (plant state)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="dtheta1_true" valueReference="16" description="true hub angular velocity of motor 1 (plant state)" causality="output" variability="continuous">
      <Real unit="rad/s" derivative="15"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="dtheta2_true" valueReference="17" description="true hub angular velocity of motor 2 (relative) (plant state)" causality="output" variability="continuous">
      <Real unit="rad/s" derivative="16"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="alpha1_true" valueReference="18" description="true deflection of link 1 with respect to hub 1 (plant state)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="alpha2_true" valueReference="19" description="true deflection of link 2 with respect to hub 2 (plant state)" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="dalpha1_true" valueReference="20" description="true deflection rate of link 1 (plant state)" causality="output" variability="continuous">
      <Real unit="rad/s" derivative="19"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="dalpha2_true" valueReference="21" description="true deflection rate of link 2 (plant state)" causality="output" variability="continuous">
      <Real unit="rad/s" derivative="20"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="m_link1" valueReference="22" description="mass of link 1 (default: paper Table 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.49"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="m_link2" valueReference="23" description="mass of link 2 (default: paper Table 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.42"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="L1" valueReference="24" description="length of link 1 (joint 1 to joint 2) (default: paper Table 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.35"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="L2" valueReference="25" description="length of link 2 (joint 2 to tip) (default: paper Table 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.3"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="J_link1" valueReference="26" description="inertia of link 1 about joint 1 (default: paper Table 1 (= m L^2/3))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.02"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="J_link2" valueReference="27" description="inertia of link 2 about joint 2 (default: paper Table 1 (= m L^2/3))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.013"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="lc2" valueReference="28" description="centre of mass of link 2 from joint 2 (0: link 2 balanced about its joint, no h coupling without payload) (default: derived: L2/2, uniform link (consistent with J = m L^2/3 of Table 1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.15"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="m_elbow" valueReference="29" description="point mass at the tip of link 1 besides link 2 (motor 2 + harmonic drive) (default: derived: vendor stage-2 total 1.578 kg minus m_link2 0.42 kg = 1.158 kg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="1.158"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="J_hub1" valueReference="30" description="hub 1 inertia at the joint (Kg^2 J_rotor + fixture) (default: derived from vendor rows: 100^2*6.28e-6 + 7.3616e-4 = 0.06353616)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.06353616"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="J_hub2" valueReference="31" description="hub 2 inertia at the joint (Kg^2 J_rotor + fixture) (default: derived from vendor rows: 50^2*1.03e-6 + 4.4455e-4 = 0.00301955)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.00301955"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="Ks1" valueReference="32" description="torsional stiffness of link 1 (default: paper Table 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" start="22.0"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="Ks2" valueReference="33" description="torsional stiffness of link 2 (default: paper Table 1 (vendor measured value also 2.5))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m/rad" start="2.5"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="B1" valueReference="34" description="viscous damping of hub 1 on theta1' (default: vendor row (identified from open-loop steps))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="4.0"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="B2" valueReference="35" description="viscous damping of hub 2 on theta2' (default: vendor row (identified from open-loop steps))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="1.5"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="B_link1" valueReference="36" description="structural damping of link 1 on alpha1' (default: vendor row (neglected))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="B_link2" valueReference="37" description="structural damping of link 2 on alpha2' (default: vendor row (impulse test))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="0.0856"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="m_payload" valueReference="38" description="point payload at the tip of link 2 (default: our choice: no payload in the paper)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="b_r1" valueReference="39" description="right deadzone breakpoint, joint 1 (default: paper Sections 4 and 5.2 (b_r = 1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="b_r2" valueReference="40" description="right deadzone breakpoint, joint 2 (default: paper Sections 4 and 5.2 (b_r = 1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="b_l1" valueReference="41" description="left deadzone breakpoint, joint 1 (default: paper Sections 4 and 5.2 (b_l = -1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="-1.0"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="b_l2" valueReference="42" description="left deadzone breakpoint, joint 2 (default: paper Sections 4 and 5.2 (b_l = -1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="-1.0"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="dz_slope1" valueReference="43" description="deadzone slope h, joint 1 (default: plant notes (paper eq. 2, slope taken as 1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="dz_slope2" valueReference="44" description="deadzone slope h, joint 2 (default: plant notes (paper eq. 2, slope taken as 1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="saturation_enabled" valueReference="45" description="limit the commanded torque to +-tau_max (default: plant notes: off for the paper's simulation scenario)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="tau_max1" valueReference="46" description="joint 1 torque limit (Ktg * current limit) (default: derived from vendor rows: 8.925 * 0.94 = 8.3895)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="8.3895"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="tau_max2" valueReference="47" description="joint 2 torque limit (Ktg * current limit) (default: derived from vendor rows: 0.87 * 1.2 = 1.044)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.044"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="substeps" valueReference="48" description="RK4 substeps per communication step (default: our choice: 1 keeps RK4 stable and accurate at dt = 1 ms (fastest eigenvalue about -530 1/s, |lambda dt| = 0.53 &lt; 2.78; see docs/plant.md))" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="theta1_0" valueReference="49" description="initial hub angle 1 (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="alpha1_0" valueReference="50" description="initial deflection of link 1 (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="theta2_0" valueReference="51" description="initial hub angle 2 (relative) (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="alpha2_0" valueReference="52" description="initial deflection of link 2 (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="dtheta1_0" valueReference="53" description="initial theta1' (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="dalpha1_0" valueReference="54" description="initial alpha1' (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="dtheta2_0" valueReference="55" description="initial theta2' (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="dalpha2_0" valueReference="56" description="initial alpha2' (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="encoder_lines" valueReference="57" description="encoder lines per motor revolution (quadrature); 0 = hub angles unquantised (default: our choice: off (the rig: 1024, paper Section 5.1))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="gear_ratio1" valueReference="58" description="gear ratio between motor-1 encoder and joint 1 (default: vendor row (harmonic drive, 100))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="100.0"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="gear_ratio2" valueReference="59" description="gear ratio between motor-2 encoder and joint 2 (default: vendor row (harmonic drive, 50))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="50.0"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="deflection_noise_std1" valueReference="60" description="std of white strain-gauge noise on alpha1; 0 = off (default: our choice: off)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="deflection_noise_std2" valueReference="61" description="std of white strain-gauge noise on alpha2; 0 = off (default: our choice: off)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="noise_seed" valueReference="62" description="seed of the strain-gauge noise generator (xoshiro256** seeded by splitmix64; integer value) (default: our choice)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="encoder_velocity_cutoff" valueReference="63" description="cutoff of the 2nd-order differentiating filter for hub velocities; 0 = true velocities (default: our choice: off (vendor: 2 pi 40))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="deflection_velocity_cutoff" valueReference="64" description="cutoff of the 2nd-order differentiating filter for deflection rates; 0 = true rates (default: our choice: off (vendor: 2 pi 2))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="velocity_filter_damping" valueReference="65" description="damping ratio of both velocity filters (default: vendor row (0.9))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.9"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="coulomb_friction1" valueReference="66" description="Coulomb friction on hub 1; 0 = off (default: our choice: off)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="coulomb_friction2" valueReference="67" description="Coulomb friction on hub 2; 0 = off (default: our choice: off)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="coulomb_smoothing_velocity" valueReference="68" description="friction = -Fc tanh(theta'/v): the v (default: our choice: keeps the per-step friction explicit-stable (Fc dt/(2 J_hub2) ~ 0.02 rad/s for Fc = 0.1 N m))" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="0.05"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="ddtheta1" valueReference="69" description="hub angular acceleration of motor 1 (Model Exchange: derivative of dtheta1_true; 0 in co-simulation)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="17"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="ddalpha1" valueReference="70" description="deflection acceleration of link 1 (Model Exchange: derivative of dalpha1_true; 0 in co-simulation)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="21"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="ddtheta2" valueReference="71" description="hub angular acceleration of motor 2 (Model Exchange: derivative of dtheta2_true; 0 in co-simulation)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="18"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="ddalpha2" valueReference="72" description="deflection acceleration of link 2 (Model Exchange: derivative of dalpha2_true; 0 in co-simulation)" causality="local" variability="continuous" initial="calculated">
      <Real unit="rad/s2" derivative="22"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="15"/>
      <Unknown index="4" dependencies="16"/>
      <Unknown index="5" dependencies="17"/>
      <Unknown index="6" dependencies="18"/>
      <Unknown index="7" dependencies="19"/>
      <Unknown index="8" dependencies="20"/>
      <Unknown index="9" dependencies="21"/>
      <Unknown index="10" dependencies="22"/>
      <Unknown index="11" dependencies="1"/>
      <Unknown index="12" dependencies="2"/>
      <Unknown index="13" dependencies="15 19 16 20"/>
      <Unknown index="14" dependencies="15 19 16 20"/>
      <Unknown index="15" dependencies="15"/>
      <Unknown index="16" dependencies="16"/>
      <Unknown index="17" dependencies="17"/>
      <Unknown index="18" dependencies="18"/>
      <Unknown index="19" dependencies="19"/>
      <Unknown index="20" dependencies="20"/>
      <Unknown index="21" dependencies="21"/>
      <Unknown index="22" dependencies="22"/>
    </Outputs>
    <Derivatives>
      <Unknown index="17" dependencies="17"/>
      <Unknown index="21" dependencies="21"/>
      <Unknown index="18" dependencies="18"/>
      <Unknown index="22" dependencies="22"/>
      <Unknown index="70" dependencies="19 16 20 17 21 18 22 1 2"/>
      <Unknown index="71" dependencies="19 16 20 17 21 18 22 1 2"/>
      <Unknown index="72" dependencies="19 16 20 17 21 18 22 1 2"/>
      <Unknown index="73" dependencies="19 16 20 17 21 18 22 1 2"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="4" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="5" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="6" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="7" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="8" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="9" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="10" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="11" dependencies="1 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="12" dependencies="2 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="13" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="14" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="15" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="16" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="17" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="18" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="19" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="20" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="21" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="22" dependencies="23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="70" dependencies="1 2 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="71" dependencies="1 2 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="72" dependencies="1 2 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
      <Unknown index="73" dependencies="1 2 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
