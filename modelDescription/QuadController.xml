<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="QuadController" guid="@GUID@"
  description="Position control (PD, PID, MRAC, CMRAC, PMRAC), attitude loop, setpoint generator with generalized time and hybrid-automaton mission manager"
  author="quadfmu developers" version="0.1.0" license="BSD-2-Clause"
  generationTool="hand-written, checked and packaged by fmu_build"
  variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="QuadController" needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"
    maxOutputDerivativeOrder="0" canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Mode switches, touchdowns, recharges, saturation and other events of the model"/>
    <Category name="logStatusWarning" description="Messages with status fmi2Warning: the computation goes on but something is not right"/>
    <Category name="logStatusDiscard" description="Messages with status fmi2Discard"/>
    <Category name="logStatusError" description="Messages with status fmi2Error: why a call failed (always logged)"/>
    <Category name="logStatusFatal" description="Messages with status fmi2Fatal"/>
    <Category name="logCalls" description="Every FMI function call with the state it found the instance in (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.002"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="pos.x" valueReference="1" causality="input" variability="continuous"
      description="Measured position, NED (x)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="pos.y" valueReference="2" causality="input" variability="continuous"
      description="Measured position, NED (y)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="pos.z" valueReference="3" causality="input" variability="continuous"
      description="Measured position, NED (z)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="vel.x" valueReference="4" causality="input" variability="continuous"
      description="Measured velocity, NED (x)">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="vel.y" valueReference="5" causality="input" variability="continuous"
      description="Measured velocity, NED (y)">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="vel.z" valueReference="6" causality="input" variability="continuous"
      description="Measured velocity, NED (z)">
      <Real unit="m/s" start="0.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="att.w" valueReference="7" causality="input" variability="continuous"
      description="Measured attitude quaternion, body to NED (w); an all-zero quaternion means no measurement yet">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="att.x" valueReference="8" causality="input" variability="continuous"
      description="Measured attitude quaternion, body to NED (x)">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="att.y" valueReference="9" causality="input" variability="continuous"
      description="Measured attitude quaternion, body to NED (y)">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="att.z" valueReference="10" causality="input" variability="continuous"
      description="Measured attitude quaternion, body to NED (z)">
      <Real unit="1" start="0.0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="battery.voltage" valueReference="11" causality="input" variability="continuous"
      description="Loaded battery voltage (voltage return policy, telemetry)">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="on_ground" valueReference="12" causality="input" variability="discrete"
      description="Resting on the ground, from the plant">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="charge_complete" valueReference="13" causality="input" variability="discrete"
      description="Battery restored on the pad, from the plant">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="thrust_cmd" valueReference="14" causality="output" variability="continuous"
      description="Collective thrust command T_c = |f_d|, eq. (11), never above thrust_max">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="omega_cmd.x" valueReference="15" causality="output" variability="continuous"
      description="Body-rate command, FRD (x)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="omega_cmd.y" valueReference="16" causality="output" variability="continuous"
      description="Body-rate command, FRD (y)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="omega_cmd.z" valueReference="17" causality="output" variability="continuous"
      description="Body-rate command, FRD (z)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="armed" valueReference="18" causality="output" variability="discrete"
      description="Arm (true) or disarm the motors">
      <Boolean/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="att_sp.w" valueReference="19" causality="output" variability="continuous"
      description="Desired attitude R_d, body to NED (w)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="att_sp.x" valueReference="20" causality="output" variability="continuous"
      description="Desired attitude R_d, body to NED (x)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="att_sp.y" valueReference="21" causality="output" variability="continuous"
      description="Desired attitude R_d, body to NED (y)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="att_sp.z" valueReference="22" causality="output" variability="continuous"
      description="Desired attitude R_d, body to NED (z)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="mode" valueReference="23" causality="output" variability="discrete"
      description="Mission mode q: -1 take-off, 0 trajectory approach, 1 tracking, 2 landing approach, 3 landing, 4 disarm">
      <Integer/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="emergency" valueReference="24" causality="output" variability="discrete"
      description="Emergency-landing flag j">
      <Boolean/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="t_gen" valueReference="25" causality="output" variability="continuous"
      description="Generalized time, eq. (36): the value this step sampled p_r at">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="theta_hat" valueReference="26" causality="output" variability="continuous"
      description="Estimated thrust loss Delta T_c (newtons, positive when the battery sags)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="thrust_loss_est" valueReference="27" causality="output" variability="continuous"
      description="Normalized estimate theta_hat / T_ff, T_ff = |m (a_d - g e3)| + theta_hat the thrust commanded for the setpoint acceleration: equals 1 - lambda once the loss is compensated, in any manoeuvre">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="dT_M" valueReference="28" causality="output" variability="continuous"
      description="Current return threshold Delta T_M, eq. (44)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="sp.pos.x" valueReference="29" causality="output" variability="continuous"
      description="Position setpoint p_d, eq. (42) (x)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="sp.pos.y" valueReference="30" causality="output" variability="continuous"
      description="Position setpoint p_d, eq. (42) (y)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="sp.pos.z" valueReference="31" causality="output" variability="continuous"
      description="Position setpoint p_d, eq. (42) (z)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="sp.vel.x" valueReference="32" causality="output" variability="continuous"
      description="Velocity setpoint v_d, eq. (40) (x)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="sp.vel.y" valueReference="33" causality="output" variability="continuous"
      description="Velocity setpoint v_d, eq. (40) (y)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="sp.vel.z" valueReference="34" causality="output" variability="continuous"
      description="Velocity setpoint v_d, eq. (40) (z)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="sp.acc.x" valueReference="35" causality="output" variability="continuous"
      description="Acceleration setpoint a_d, eq. (41) (x)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="sp.acc.y" valueReference="36" causality="output" variability="continuous"
      description="Acceleration setpoint a_d, eq. (41) (y)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="sp.acc.z" valueReference="37" causality="output" variability="continuous"
      description="Acceleration setpoint a_d, eq. (41) (z)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="ref.pos.x" valueReference="38" causality="output" variability="continuous"
      description="Reference trajectory p_r(t_gen) (x)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="ref.pos.y" valueReference="39" causality="output" variability="continuous"
      description="Reference trajectory p_r(t_gen) (y)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="ref.pos.z" valueReference="40" causality="output" variability="continuous"
      description="Reference trajectory p_r(t_gen) (z)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="tracking_error" valueReference="41" causality="output" variability="continuous"
      description="|p - p_r(t_gen)|">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="mission_status" valueReference="42" causality="output" variability="discrete"
      description="Mission status: 0 running, 1 complete, 2 emergency">
      <Integer/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="return_count" valueReference="43" causality="output" variability="discrete"
      description="Safe returns started">
      <Integer/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="mass" valueReference="44" causality="parameter" variability="fixed"
      description="Vehicle mass m (nominal, as the controller believes it)">
      <Real unit="kg" min="1e-06" start="0.8"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="g" valueReference="45" causality="parameter" variability="fixed"
      description="Gravitational acceleration">
      <Real unit="m/s2" min="0" start="9.81"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="controller" valueReference="46" causality="parameter" variability="fixed"
      description="Position controller: 0 pd, 1 pid, 2 mrac, 3 cmrac, 4 pmrac">
      <Integer min="0" max="4" start="4"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="kp.xy" valueReference="47" causality="parameter" variability="fixed"
      description="Position gain K_p, north and east, eq. (17)">
      <Real unit="N/m" min="0" start="16.0"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="kp.z" valueReference="48" causality="parameter" variability="fixed"
      description="Position gain K_p, down, eq. (17)">
      <Real unit="N/m" min="0" start="10.0"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="kv.xy" valueReference="49" causality="parameter" variability="fixed"
      description="Velocity gain K_v, north and east, eq. (17)">
      <Real unit="N.s/m" min="0" start="10.0"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="kv.z" valueReference="50" causality="parameter" variability="fixed"
      description="Velocity gain K_v, down, eq. (17)">
      <Real unit="N.s/m" min="0" start="5.0"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="ki.xy" valueReference="51" causality="parameter" variability="fixed"
      description="Integral gain of the PID comparison, north and east">
      <Real unit="N/m" min="0" start="4.0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="ki.z" valueReference="52" causality="parameter" variability="fixed"
      description="Integral gain of the PID comparison, down">
      <Real unit="N/m" min="0" start="4.0"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="gamma_theta" valueReference="53" causality="parameter" variability="fixed"
      description="Adaptation gain gamma_Theta, eqs. (26), (33); 0: derived so that the estimation loop's dominant time constant is adapt.tau (docs/controllers.md)">
      <Real unit="1" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="theta_min" valueReference="54" causality="parameter" variability="fixed"
      description="Lower bound of theta_hat kept by the projection operator">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="theta_max" valueReference="55" causality="parameter" variability="fixed"
      description="Upper bound of theta_hat kept by the projection operator (default m g: estimated loss up to 0.5)">
      <Real unit="N" start="7.848"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="theta_init" valueReference="56" causality="parameter" variability="fixed"
      description="Initial estimate, and its value after a recharge">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="cmrac.l" valueReference="57" causality="parameter" variability="fixed"
      description="Output-injection gain L (diagonal) of the CMRAC reference model, eq. (29)">
      <Real unit="1/s" min="0" start="1.0"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="pmrac.k_pr" valueReference="58" causality="parameter" variability="fixed"
      description="Predictor gain: A_pr = -k_pr I, eq. (31) (erratum 8: must be &gt; 0)">
      <Real unit="1/s" min="0" start="10.0"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="att.k" valueReference="59" causality="parameter" variability="fixed"
      description="Attitude gain of the rate command law, roll and pitch">
      <Real unit="1/s" min="0" start="38.0"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="omega_max" valueReference="60" causality="parameter" variability="fixed"
      description="Saturation of the body-rate command">
      <Real unit="rad/s" min="0" start="3.5"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="yaw_sp" valueReference="61" causality="parameter" variability="tunable"
      description="Yaw setpoint (tunable)">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="dT_M_max" valueReference="62" causality="parameter" variability="fixed"
      description="Upper bound Delta T_M^Max of the return threshold, eq. (44) (Table 1)">
      <Real unit="1" min="0" max="1" start="0.2"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="delta_M" valueReference="63" causality="parameter" variability="fixed"
      description="Hysteresis delta_M on the return threshold (Table 1)">
      <Real unit="1" min="0" max="1" start="0.05"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="dT_crit" valueReference="64" causality="parameter" variability="fixed"
      description="Critical thrust loss Delta T_crit: land where the vehicle is (Table 1)">
      <Real unit="1" min="0" max="1" start="0.35"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="delta_crit" valueReference="65" causality="parameter" variability="fixed"
      description="Hysteresis delta_crit on the critical threshold (Table 1)">
      <Real unit="1" min="0" max="1" start="0.03"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="K_eps" valueReference="66" causality="parameter" variability="fixed"
      description="Setpoint gain K_eps, eqs. (40), (41) (Table 1)">
      <Real unit="1/s" min="0" start="0.5"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="v_traj" valueReference="67" causality="parameter" variability="fixed"
      description="Reference trajectory speed (Table 1)">
      <Real unit="m/s" min="0" start="0.5"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="v_M" valueReference="68" causality="parameter" variability="fixed"
      description="Setpoint velocity saturation v_M, eq. (40) (Table 1)">
      <Real unit="m/s" min="0" start="0.8"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="z_traj" valueReference="69" causality="parameter" variability="fixed"
      description="Trajectory altitude as NED z (negative above ground) (Table 1)">
      <Real unit="m" start="-1.5"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="r_m" valueReference="70" causality="parameter" variability="fixed"
      description="Landing approach ends within r_m of the pad (Table 1)">
      <Real unit="m" min="0" start="0.15"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="r_t" valueReference="71" causality="parameter" variability="fixed"
      description="Landing falls back to approach beyond r_t of the pad (Table 1)">
      <Real unit="m" min="0" start="0.25"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="h_a" valueReference="72" causality="parameter" variability="fixed"
      description="Altitude below which the motors are disarmed (Table 1)">
      <Real unit="m" min="0" start="0.05"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="R_m" valueReference="73" causality="parameter" variability="fixed"
      description="Tracking starts within R_m of p_r(t_gen) (Table 1)">
      <Real unit="m" min="0" start="0.07"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="R_t" valueReference="74" causality="parameter" variability="fixed"
      description="Tracking falls back to approach beyond R_t (Table 1)">
      <Real unit="m" min="0" start="0.13"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="eps_z" valueReference="75" causality="parameter" variability="fixed"
      description="Take-off ends within eps_z of z_traj (Table 1)">
      <Real unit="m" min="0" start="0.1"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="K_safety" valueReference="76" causality="parameter" variability="fixed"
      description="Safety factor K of eq. (44)">
      <Real unit="1" min="0" start="0.9"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="T_batt" valueReference="77" causality="parameter" variability="fixed"
      description="Hover time at which the thrust loss reaches 30%, eq. (44); 0: from the calibration">
      <Real unit="s" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="T_land" valueReference="78" causality="parameter" variability="fixed"
      description="Time to descend from the cruise altitude to the ground, eq. (44)">
      <Real unit="s" min="0" start="10.0"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="calibration_file" valueReference="79" causality="parameter" variability="fixed"
      description="Endurance-test calibration (JSON: dT_fun and T_batt; losses in [0, 1), knot times in [0, 1e6] s); a regular file of at most 16 MiB, path absolute or relative to the resources directory; empty: calibration.json in the resources">
      <String start=""/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="landing.v_M" valueReference="80" causality="parameter" variability="fixed"
      description="Velocity saturation v_M in landing (q = 3)">
      <Real unit="m/s" min="0" start="0.8"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="landing.K_eps" valueReference="81" causality="parameter" variability="fixed"
      description="Setpoint gain K_eps in landing (q = 3)">
      <Real unit="1/s" min="0" start="0.5"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="takeoff.v_M" valueReference="82" causality="parameter" variability="fixed"
      description="Velocity saturation v_M in take-off (q = -1)">
      <Real unit="m/s" min="0" start="0.8"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="takeoff.K_eps" valueReference="83" causality="parameter" variability="fixed"
      description="Setpoint gain K_eps in take-off (q = -1)">
      <Real unit="1/s" min="0" start="0.5"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="pad.x" valueReference="84" causality="parameter" variability="fixed"
      description="Charging pad position, north">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="pad.y" valueReference="85" causality="parameter" variability="fixed"
      description="Charging pad position, east">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="trajectory" valueReference="86" causality="parameter" variability="fixed"
      description="Reference trajectory: 0 circle, 1 lawnmower, 2 waypoints (mission_file), 3 hover over the pad at z_traj (the endurance test)">
      <Integer min="0" max="3" start="0"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="circle.center.x" valueReference="87" causality="parameter" variability="fixed"
      description="Circle centre, north">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="circle.center.y" valueReference="88" causality="parameter" variability="fixed"
      description="Circle centre, east">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="circle.radius" valueReference="89" causality="parameter" variability="fixed"
      description="Circle radius">
      <Real unit="m" min="0" start="1.5"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="lawn.x0" valueReference="90" causality="parameter" variability="fixed"
      description="Lawnmower rectangle corner, north">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="lawn.y0" valueReference="91" causality="parameter" variability="fixed"
      description="Lawnmower rectangle corner, east">
      <Real unit="m" start="-2.0"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="lawn.x1" valueReference="92" causality="parameter" variability="fixed"
      description="Lawnmower rectangle opposite corner, north">
      <Real unit="m" start="5.0"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="lawn.y1" valueReference="93" causality="parameter" variability="fixed"
      description="Lawnmower rectangle opposite corner, east">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="lawn.spacing" valueReference="94" causality="parameter" variability="fixed"
      description="Distance between lawnmower lines">
      <Real unit="m" min="0" start="1.0"/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="mission_file" valueReference="95" causality="parameter" variability="fixed"
      description="Waypoints (JSON, coordinates within 1e6 m) for trajectory = 2; a regular file of at most 16 MiB, path absolute or relative to the resources directory">
      <String start="waypoints.json"/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="mission_enabled" valueReference="96" causality="parameter" variability="fixed"
      description="true: battery-aware mission manager; false: take off and track the trajectory forever">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="t_gen_end" valueReference="97" causality="parameter" variability="fixed"
      description="Generalized time at which the mission is complete; 0: persistent surveillance">
      <Real unit="s" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="return_policy" valueReference="98" causality="parameter" variability="fixed"
      description="Return decision: 0 thrust_loss (the estimate against the threshold of eq. 44: the paper), 1 voltage (the loaded voltage: PX4-like)">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 99 -->
    <ScalarVariable name="voltage_return" valueReference="99" causality="parameter" variability="fixed"
      description="Voltage policy: return below this loaded voltage">
      <Real unit="V" min="0" start="14.0"/>
    </ScalarVariable>
    <!-- 100 -->
    <ScalarVariable name="voltage_critical" valueReference="100" causality="parameter" variability="fixed"
      description="Voltage policy: land in place below this loaded voltage">
      <Real unit="V" min="0" start="13.2"/>
    </ScalarVariable>
    <!-- 101 -->
    <ScalarVariable name="att.k_yaw" valueReference="101" causality="parameter" variability="fixed"
      description="Attitude gain of the rate command law, yaw">
      <Real unit="1/s" min="0" start="4.0"/>
    </ScalarVariable>
    <!-- 102 -->
    <ScalarVariable name="ki.limit" valueReference="102" causality="parameter" variability="fixed"
      description="Anti-windup bound of the PID integral force, per axis">
      <Real unit="N" min="0" start="5.0"/>
    </ScalarVariable>
    <!-- 103 -->
    <ScalarVariable name="resume_radius" valueReference="103" causality="parameter" variability="fixed"
      description="Resuming from the landing modes enters tracking within this distance of p_r(t_gen), the approach beyond; the text's intermediate value (R_m + R_t)/2 by default">
      <Real unit="m" min="0" start="0.1"/>
    </ScalarVariable>
    <!-- 104 -->
    <ScalarVariable name="voltage_filter_tau" valueReference="104" causality="parameter" variability="fixed"
      description="Voltage policy: time constant of the filter on the loaded voltage (0: none)">
      <Real unit="s" min="0" start="1.0"/>
    </ScalarVariable>
    <!-- 105 -->
    <ScalarVariable name="charge_timeout" valueReference="105" causality="parameter" variability="fixed"
      description="Disarmed on the pad this long without charge_complete ends the mission (status emergency); 0: wait forever">
      <Real unit="s" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 106 -->
    <ScalarVariable name="adapt.max_axis_error" valueReference="106" causality="parameter" variability="fixed"
      description="The adaptive law pauses while the measured thrust axis is farther than this from the commanded one (R ~ R_d does not hold); default sqrt(2 x 0.01): the false loss 1 - cos of an axis error within it stays below 0.01">
      <Real unit="rad" min="0" start="0.14"/>
    </ScalarVariable>
    <!-- 107 -->
    <ScalarVariable name="thrust_max" valueReference="107" causality="parameter" variability="fixed"
      description="Actuator limit of the collective thrust command (the plant's thrust_max): thrust_cmd never exceeds it, and the adaptive law freezes while the command is limited">
      <Real unit="N" min="1e-06" start="16.0"/>
    </ScalarVariable>
    <!-- 108 -->
    <ScalarVariable name="adapt.tau" valueReference="108" causality="parameter" variability="fixed"
      description="Design time constant of the thrust-loss estimate: with gamma_theta = 0 the adaptive law's gain puts the dominant root of its linearized hover estimation loop at -1/adapt.tau (docs/controllers.md)">
      <Real unit="s" min="1e-06" start="1.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <!-- Outputs are computed in fmi2DoStep (and at initialization) only: none depends
         directly on an input set after the step, hence dependencies="". -->
    <Outputs>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
    </Outputs>
    <!-- InitialUnknowns: what each output depends on in initialization mode (inputs and
         parameters), exactly as the model computes it; tests/initial_dependencies.rs
         measures it by perturbing every known and fails, printing this block, when it
         differs. -->
    <InitialUnknowns>
      <Unknown index="14" dependencies=""/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="16" dependencies=""/>
      <Unknown index="17" dependencies=""/>
      <Unknown index="18" dependencies=""/>
      <Unknown index="19" dependencies=""/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies="56"/>
      <Unknown index="27" dependencies="56"/>
      <Unknown index="28" dependencies="1 2 62 68 76 77 78 79 84 85"/>
      <Unknown index="29" dependencies="1"/>
      <Unknown index="30" dependencies="2"/>
      <Unknown index="31" dependencies="3"/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies="84 86 87 89 90 95"/>
      <Unknown index="39" dependencies="85 86 88 91 95"/>
      <Unknown index="40" dependencies="69 95"/>
      <Unknown index="41" dependencies="1 2 3 69 84 85 86 87 88 89 90 91 95"/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
