<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FixedTimeControllerNative" guid="{3d9e6c41-7b20-4f8a-b5d2-6e0c1f4a9c0d}" description="Neural-network fixed-time controller of the paper (Section 3), native C: the same variables as FixedTimeController and the same floating-point operations in the same order as ftlm_controller (bit-identical); needs no Python at load time." generationTool="ftlm_native/models.py" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FixedTimeControllerNative" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="FixedTimeControllerNative.c"/>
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
    <Unit name="1"/>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="N.m.s3/rad3">
      <BaseUnit kg="1" m="2" s="1" rad="-3"/>
    </Unit>
    <Unit name="rad2">
      <BaseUnit rad="2"/>
    </Unit>
    <Unit name="rad2/s2">
      <BaseUnit rad="2" s="-2"/>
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
    <ScalarVariable name="tau1" valueReference="14" description="commanded joint 1 torque, held over the next step (computation_delay = 1: computed at the previous communication point, so it does not depend on the inputs of this one; 0: from the inputs of this one; the declared dependency on every input holds for both)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="tau2" valueReference="15" description="commanded joint 2 torque, held over the next step (computation_delay = 1: computed at the previous communication point, so it does not depend on the inputs of this one; 0: from the inputs of this one; the declared dependency on every input holds for both)" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="f1_1" valueReference="16" description="tracking error f1 = theta - theta_ref (eq. 12), joint 1" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="f1_2" valueReference="17" description="tracking error f1 = theta - theta_ref (eq. 12), joint 2" causality="output" variability="continuous">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="f2_1" valueReference="18" description="velocity error f2 = dtheta - lambda1 (eq. 13), joint 1" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="f2_2" valueReference="19" description="velocity error f2 = dtheta - lambda1 (eq. 13), joint 2" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="lambda1_1" valueReference="20" description="virtual control lambda1 (eq. 14), joint 1" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="lambda1_2" valueReference="21" description="virtual control lambda1 (eq. 14), joint 2" causality="output" variability="continuous">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="dlambda1_1" valueReference="22" description="time derivative of lambda1 along the trajectory, joint 1" causality="output" variability="continuous">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="dlambda1_2" valueReference="23" description="time derivative of lambda1 along the trajectory, joint 2" causality="output" variability="continuous">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="barrier_1" valueReference="24" description="barrier Lyapunov value L1 (eq. 15), joint 1" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="barrier_2" valueReference="25" description="barrier Lyapunov value L1 (eq. 15), joint 2" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="nn_dynamics_1" valueReference="26" description="output psi^T Z(S) of the dynamics network, joint 1" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="nn_dynamics_2" valueReference="27" description="output psi^T Z(S) of the dynamics network, joint 2" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="nn_deadzone_1" valueReference="28" description="output psi_tau^T Z(S_tau) of the deadzone network, joint 1" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="nn_deadzone_2" valueReference="29" description="output psi_tau^T Z(S_tau) of the deadzone network, joint 2" causality="output" variability="continuous">
      <Real unit="N.m"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="weight_norm_1" valueReference="30" description="norm of the dynamics network's weights, joint 1" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="weight_norm_2" valueReference="31" description="norm of the dynamics network's weights, joint 2" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="weight_tau_norm_1" valueReference="32" description="norm of the deadzone network's weights, joint 1" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="weight_tau_norm_2" valueReference="33" description="norm of the deadzone network's weights, joint 2" causality="output" variability="continuous">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="barrier_status" valueReference="34" description="0: |f1| &lt; k_b on both joints; 1: barrier violated (barrier_guard = 1: at the last sample; barrier_guard = 0: the controller has stopped for good, torque 0)" causality="output" variability="discrete">
      <Integer/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="K11_1" valueReference="35" description="virtual-control gain of the L1^(1/2) term (eq. 14), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="40.0"/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="K11_2" valueReference="36" description="virtual-control gain of the L1^(1/2) term (eq. 14), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="30.0"/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="K12_1" valueReference="37" description="virtual-control gain of the L1^2 term (eq. 14), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="10.0"/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="K12_2" valueReference="38" description="virtual-control gain of the L1^2 term (eq. 14), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="15.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="K21_1" valueReference="39" description="gain of the smoothed sign term (eq. 22), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="K21_2" valueReference="40" description="gain of the smoothed sign term (eq. 22), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="0.1"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="K22_1" valueReference="41" description="gain of the cubic term (eq. 22), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s3/rad3" start="0.001"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="K22_2" valueReference="42" description="gain of the cubic term (eq. 22), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s3/rad3" start="0.01"/>
    </ScalarVariable>
    <!-- index 44 -->
    <ScalarVariable name="vartheta1_1" valueReference="43" description="f1^2 smoothing threshold (Remark 2), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad2" start="0.01"/>
    </ScalarVariable>
    <!-- index 45 -->
    <ScalarVariable name="vartheta1_2" valueReference="44" description="f1^2 smoothing threshold (Remark 2), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad2" start="0.001"/>
    </ScalarVariable>
    <!-- index 46 -->
    <ScalarVariable name="vartheta2_1" valueReference="45" description="f2^2 smoothing threshold (Remark 3), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad2/s2" start="10.0"/>
    </ScalarVariable>
    <!-- index 47 -->
    <ScalarVariable name="vartheta2_2" valueReference="46" description="f2^2 smoothing threshold (Remark 3), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad2/s2" start="10.0"/>
    </ScalarVariable>
    <!-- index 48 -->
    <ScalarVariable name="mu_1" valueReference="47" description="virtual-control damping mu (eq. 14), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="0.1"/>
    </ScalarVariable>
    <!-- index 49 -->
    <ScalarVariable name="mu_2" valueReference="48" description="virtual-control damping mu (eq. 14), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="0.1"/>
    </ScalarVariable>
    <!-- index 50 -->
    <ScalarVariable name="Gamma_1" valueReference="49" description="adaptation rate of the dynamics network, Gamma I (eq. 32), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="100.0"/>
    </ScalarVariable>
    <!-- index 51 -->
    <ScalarVariable name="Gamma_2" valueReference="50" description="adaptation rate of the dynamics network, Gamma I (eq. 32), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="100.0"/>
    </ScalarVariable>
    <!-- index 52 -->
    <ScalarVariable name="Gamma_tau_1" valueReference="51" description="adaptation rate of the deadzone network, Gamma_tau I (eq. 33), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="100.0"/>
    </ScalarVariable>
    <!-- index 53 -->
    <ScalarVariable name="Gamma_tau_2" valueReference="52" description="adaptation rate of the deadzone network, Gamma_tau I (eq. 33), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="100.0"/>
    </ScalarVariable>
    <!-- index 54 -->
    <ScalarVariable name="sigma_1" valueReference="53" description="leakage of the dynamics network (eq. 32), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.8"/>
    </ScalarVariable>
    <!-- index 55 -->
    <ScalarVariable name="sigma_2" valueReference="54" description="leakage of the dynamics network (eq. 32), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.5"/>
    </ScalarVariable>
    <!-- index 56 -->
    <ScalarVariable name="sigma_tau_1" valueReference="55" description="leakage of the deadzone network (eq. 33), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 57 -->
    <ScalarVariable name="sigma_tau_2" valueReference="56" description="leakage of the deadzone network (eq. 33), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.8"/>
    </ScalarVariable>
    <!-- index 58 -->
    <ScalarVariable name="xi_1" valueReference="57" description="Gaussian width of Z(S) (eq. 10), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="4.0"/>
    </ScalarVariable>
    <!-- index 59 -->
    <ScalarVariable name="xi_2" valueReference="58" description="Gaussian width of Z(S) (eq. 10), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="4.0"/>
    </ScalarVariable>
    <!-- index 60 -->
    <ScalarVariable name="xi_tau_1" valueReference="59" description="Gaussian width of Z(S_tau) (eq. 10), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <!-- index 61 -->
    <ScalarVariable name="xi_tau_2" valueReference="60" description="Gaussian width of Z(S_tau) (eq. 10), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="2.0"/>
    </ScalarVariable>
    <!-- index 62 -->
    <ScalarVariable name="k_b_1" valueReference="61" description="barrier bound on |theta - theta_ref| (eq. 15), joint 1 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.6"/>
    </ScalarVariable>
    <!-- index 63 -->
    <ScalarVariable name="k_b_2" valueReference="62" description="barrier bound on |theta - theta_ref| (eq. 15), joint 2 (default: paper Section 4.1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0.4"/>
    </ScalarVariable>
    <!-- index 64 -->
    <ScalarVariable name="barrier_guard" valueReference="63" description="barrier guard: 0 = stop with an error, 1 = continue with a saturated barrier" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 65 -->
    <ScalarVariable name="variant" valueReference="64" description="0 = the paper's law as written (hub angles); 1 = the same law on the composite output theta + beta alpha (ftlm_controller.variants)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- index 66 -->
    <ScalarVariable name="beta_1" valueReference="65" description="variant 1: deflection weight in the tracked output theta + beta alpha, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 67 -->
    <ScalarVariable name="beta_2" valueReference="66" description="variant 1: deflection weight in the tracked output theta + beta alpha, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 68 -->
    <ScalarVariable name="gamma_1" valueReference="67" description="variant 1: extra deflection-rate weight in the fed rate, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 69 -->
    <ScalarVariable name="gamma_2" valueReference="68" description="variant 1: extra deflection-rate weight in the fed rate, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- index 70 -->
    <ScalarVariable name="discretisation_1" valueReference="69" description="joint 1: 0 = explicit (the law as written at the sample), 1 = implicit (the f2 terms of eq. 22 at the one-sample prediction of f2 through the nominal hub model)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 71 -->
    <ScalarVariable name="discretisation_2" valueReference="70" description="joint 2: 0 = explicit (the law as written at the sample), 1 = implicit (the f2 terms of eq. 22 at the one-sample prediction of f2 through the nominal hub model)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 72 -->
    <ScalarVariable name="computation_delay" valueReference="71" description="1 = the torque is computed at t_k from the inputs at t_k (state predicted to t_k+1 with the nominal hub model) and output from t_k+1 on, 0 before the first step; 0 = output at t_k from the inputs at t_k (direct feedthrough)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 73 -->
    <ScalarVariable name="nominal_inertia_1" valueReference="72" description="hub inertia of the nominal hub model, joint 1 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.06354"/>
    </ScalarVariable>
    <!-- index 74 -->
    <ScalarVariable name="nominal_inertia_2" valueReference="73" description="hub inertia of the nominal hub model, joint 2 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0.00302"/>
    </ScalarVariable>
    <!-- index 75 -->
    <ScalarVariable name="nominal_damping_1" valueReference="74" description="viscous damping of the nominal hub model, joint 1 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="4.0"/>
    </ScalarVariable>
    <!-- index 76 -->
    <ScalarVariable name="nominal_damping_2" valueReference="75" description="viscous damping of the nominal hub model, joint 2 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m.s/rad" start="1.5"/>
    </ScalarVariable>
    <!-- index 77 -->
    <ScalarVariable name="nominal_deadzone_right_1" valueReference="76" description="right deadzone break point of the nominal hub model, joint 1 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 78 -->
    <ScalarVariable name="nominal_deadzone_right_2" valueReference="77" description="right deadzone break point of the nominal hub model, joint 2 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="1.0"/>
    </ScalarVariable>
    <!-- index 79 -->
    <ScalarVariable name="nominal_deadzone_left_1" valueReference="78" description="left deadzone break point of the nominal hub model, joint 1 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="-1.0"/>
    </ScalarVariable>
    <!-- index 80 -->
    <ScalarVariable name="nominal_deadzone_left_2" valueReference="79" description="left deadzone break point of the nominal hub model, joint 2 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.m" start="-1.0"/>
    </ScalarVariable>
    <!-- index 81 -->
    <ScalarVariable name="nominal_deadzone_slope_1" valueReference="80" description="deadzone slope of the nominal hub model, joint 1 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- index 82 -->
    <ScalarVariable name="nominal_deadzone_slope_2" valueReference="81" description="deadzone slope of the nominal hub model, joint 2 (used by discretisation 1 and computation_delay 1)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="21" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="22" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="24" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="25" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="26" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="27" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="28" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="29" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="30" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="31" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="32" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="33" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="34" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="35" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="21" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="22" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="24" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="25" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="26" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="27" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="28" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="29" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="30" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="31" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="32" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="33" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="34" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="35" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 14 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
