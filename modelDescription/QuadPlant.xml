<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="QuadPlant" guid="@GUID@"
  description="Quadrotor dynamics (eq. 1) with momentum-theory power consumption, Rint battery (eqs. 2-8), battery-to-thrust coupling, ground contact and a charging pad"
  author="quadfmu developers" version="0.1.0" license="BSD-2-Clause"
  generationTool="hand-written, checked and packaged by fmu_build"
  variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="QuadPlant" needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"
    maxOutputDerivativeOrder="0" canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="A"><BaseUnit A="1"/></Unit>
    <Unit name="Ah"><BaseUnit A="1" s="1" factor="3600"/></Unit>
    <Unit name="F"><BaseUnit kg="-1" m="-2" s="4" A="2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="Ohm"><BaseUnit kg="1" m="2" s="-3" A="-2"/></Unit>
    <Unit name="Ohm/s"><BaseUnit kg="1" m="2" s="-4" A="-2"/></Unit>
    <Unit name="Ohm/s^0.5"/>
    <Unit name="V"><BaseUnit kg="1" m="2" s="-3" A="-1"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
    <Unit name="Wh"><BaseUnit kg="1" m="2" s="-2" factor="3600"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/></Unit>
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
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.002"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="thrust_cmd" valueReference="1" causality="input" variability="continuous"
      description="Commanded collective thrust T_c">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="omega_cmd.x" valueReference="2" causality="input" variability="continuous"
      description="Commanded body rates, FRD (x)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="omega_cmd.y" valueReference="3" causality="input" variability="continuous"
      description="Commanded body rates, FRD (y)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="omega_cmd.z" valueReference="4" causality="input" variability="continuous"
      description="Commanded body rates, FRD (z)">
      <Real unit="rad/s" start="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="armed" valueReference="5" causality="input" variability="discrete"
      description="Motors on">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="wind_force.x" valueReference="6" causality="input" variability="continuous"
      description="External force f_e, NED (x)">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="wind_force.y" valueReference="7" causality="input" variability="continuous"
      description="External force f_e, NED (y)">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="wind_force.z" valueReference="8" causality="input" variability="continuous"
      description="External force f_e, NED (z)">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="ext_battery.voltage" valueReference="9" causality="input" variability="continuous"
      description="Loaded voltage from an external battery FMU (battery_source = 1); &lt;= 0 means no measurement yet">
      <Real unit="V" start="0.0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="ext_battery.soe" valueReference="10" causality="input" variability="continuous"
      description="State of energy from an external battery FMU (battery_source = 1, soe_spline thrust model)">
      <Real unit="1" start="1.0"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="pos.x" valueReference="11" causality="output" variability="continuous"
      description="Position, NED (x)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="pos.y" valueReference="12" causality="output" variability="continuous"
      description="Position, NED (y)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="pos.z" valueReference="13" causality="output" variability="continuous"
      description="Position, NED (z)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="vel.x" valueReference="14" causality="output" variability="continuous"
      description="Velocity, NED (x)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="vel.y" valueReference="15" causality="output" variability="continuous"
      description="Velocity, NED (y)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="vel.z" valueReference="16" causality="output" variability="continuous"
      description="Velocity, NED (z)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="att.w" valueReference="17" causality="output" variability="continuous"
      description="Attitude quaternion, body to NED (w)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="att.x" valueReference="18" causality="output" variability="continuous"
      description="Attitude quaternion, body to NED (x)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="att.y" valueReference="19" causality="output" variability="continuous"
      description="Attitude quaternion, body to NED (y)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="att.z" valueReference="20" causality="output" variability="continuous"
      description="Attitude quaternion, body to NED (z)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="omega.x" valueReference="21" causality="output" variability="continuous"
      description="Body rates, FRD (x)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="omega.y" valueReference="22" causality="output" variability="continuous"
      description="Body rates, FRD (y)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="omega.z" valueReference="23" causality="output" variability="continuous"
      description="Body rates, FRD (z)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="thrust" valueReference="24" causality="output" variability="continuous"
      description="Delivered thrust lambda * clamp(thrust_cmd, 0, thrust_max)">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="thrust_effectiveness" valueReference="25" causality="output" variability="continuous"
      description="Thrust effectiveness lambda, eq. (1)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="thrust_loss" valueReference="26" causality="output" variability="continuous"
      description="True thrust loss 1 - lambda">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="power" valueReference="27" causality="output" variability="continuous"
      description="Electrical power demand P of the propulsion and avionics">
      <Real unit="W"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="battery.soe" valueReference="28" causality="output" variability="continuous"
      description="State of energy, eq. (2)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="battery.soc" valueReference="29" causality="output" variability="continuous"
      description="State of charge, eq. (3)">
      <Real unit="1"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="battery.voltage" valueReference="30" causality="output" variability="continuous"
      description="Loaded voltage U_L, eq. (6)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="battery.ocv" valueReference="31" causality="output" variability="continuous"
      description="Open-circuit voltage U_oc, eq. (7)">
      <Real unit="V"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="battery.current" valueReference="32" causality="output" variability="continuous"
      description="Current I_L, eq. (8)">
      <Real unit="A"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="battery.r0" valueReference="33" causality="output" variability="continuous"
      description="Internal resistance R0, eq. (5)">
      <Real unit="Ohm"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="on_ground" valueReference="34" causality="output" variability="discrete"
      description="Resting on the ground">
      <Boolean/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="crashed" valueReference="35" causality="output" variability="discrete"
      description="Touched down faster than max_touchdown_speed, or fell with a depleted battery">
      <Boolean/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="charge_complete" valueReference="36" causality="output" variability="discrete"
      description="Battery restored on the pad, until the next take-off">
      <Boolean/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="charge_count" valueReference="37" causality="output" variability="discrete"
      description="Completed recharges">
      <Integer/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="mass" valueReference="38" causality="parameter" variability="fixed"
      description="Vehicle mass m">
      <Real unit="kg" min="1e-06" start="0.8"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="g" valueReference="39" causality="parameter" variability="fixed"
      description="Gravitational acceleration">
      <Real unit="m/s2" min="0" start="9.81"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="init.pos.x" valueReference="40" causality="parameter" variability="fixed"
      description="Initial position, NED (z = 0 is the ground) (x)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="init.pos.y" valueReference="41" causality="parameter" variability="fixed"
      description="Initial position, NED (z = 0 is the ground) (y)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="init.pos.z" valueReference="42" causality="parameter" variability="fixed"
      description="Initial position, NED (z = 0 is the ground) (z)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="thrust_max" valueReference="43" causality="parameter" variability="fixed"
      description="Maximum collective thrust of a full battery">
      <Real unit="N" min="1e-06" start="16.0"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="rate_time_constant" valueReference="44" causality="parameter" variability="fixed"
      description="Time constant of the body-rate response; 0: rates follow omega_cmd exactly">
      <Real unit="s" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="step_max" valueReference="45" causality="parameter" variability="fixed"
      description="Largest internal RK4 step">
      <Real unit="s" min="1e-07" max="0.1" start="0.001"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="battery_source" valueReference="46" causality="parameter" variability="fixed"
      description="Battery: 0 internal Rint model, 1 external battery FMU (ext_battery.* inputs)">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="thrust_model" valueReference="47" causality="parameter" variability="fixed"
      description="Battery to thrust: 0 soe_spline (Fig. 2a), 1 voltage law (erratum 5)">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="thrust.K_U" valueReference="48" causality="parameter" variability="fixed"
      description="Slope K_U of the voltage thrust law: loss = K_U (1 - U_L / U_L_full)">
      <Real unit="1" min="0" start="1.0"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="thrust.loss_table" valueReference="49" causality="parameter" variability="fixed"
      description="Thrust loss table for soe_spline: a CSV file of 'soe,loss' rows, a regular file of at most 16 MiB (path absolute or relative to the resources directory); empty: the built-in table">
      <String start=""/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="battery.capacity" valueReference="50" causality="parameter" variability="fixed"
      description="Rated capacity Q_c of the pack, eq. (3)">
      <Real unit="Ah" min="1e-06" start="1.5"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="battery.energy" valueReference="51" causality="parameter" variability="fixed"
      description="Maximum available energy E_crit, eqs. (2), (4)">
      <Real unit="Wh" min="1e-06" start="22.2"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="battery.v_L" valueReference="52" causality="parameter" variability="fixed"
      description="Open-circuit voltage constant v_L of eq. (7)">
      <Real unit="V" min="0" start="14.4"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="battery.k_soe" valueReference="53" causality="parameter" variability="fixed"
      description="Linear SOE term of the open-circuit voltage (erratum 3; 0 gives eq. (7) exactly)">
      <Real unit="V" start="2.4"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="battery.lambda_b" valueReference="54" causality="parameter" variability="fixed"
      description="Knee amplitude lambda_b of eq. (7), negative so the voltage drops at low SOE">
      <Real unit="V" start="-2.4"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="battery.gamma" valueReference="55" causality="parameter" variability="fixed"
      description="Knee rate gamma of eq. (7)">
      <Real unit="1" min="0" start="10.0"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="battery.r0_init" valueReference="56" causality="parameter" variability="fixed"
      description="Initial internal resistance R0, eqs. (5), (6), (8)">
      <Real unit="Ohm" min="1e-09" start="0.04"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="battery.r0_drift" valueReference="57" causality="parameter" variability="fixed"
      description="Drift of the internal resistance process, eq. (5)">
      <Real unit="Ohm/s" min="0" start="1e-05"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="battery.r0_sigma" valueReference="58" causality="parameter" variability="fixed"
      description="Diffusion of the internal resistance process, eq. (5)">
      <Real unit="Ohm/s^0.5" min="0" start="0.0001"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="battery.seed" valueReference="59" causality="parameter" variability="fixed"
      description="Seed of the random generator of the R0 process">
      <Integer min="0" start="1"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="battery.soe_init" valueReference="60" causality="parameter" variability="fixed"
      description="State of energy at the start">
      <Real unit="1" min="0" max="1" start="1.0"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="battery.discharge_factor" valueReference="61" causality="parameter" variability="tunable"
      description="Discharge speed-up: 1 nominal, 1.7 drains 70% faster than expected (tunable)">
      <Real unit="1" min="0" start="1.0"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="rotor.count" valueReference="62" causality="parameter" variability="fixed"
      description="Number of rotors">
      <Integer min="1" start="4"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="rotor.radius" valueReference="63" causality="parameter" variability="fixed"
      description="Rotor radius">
      <Real unit="m" min="1e-06" start="0.0635"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="power.figure_of_merit" valueReference="64" causality="parameter" variability="fixed"
      description="Rotor figure of merit (ideal over actual induced power)">
      <Real unit="1" min="1e-06" max="1" start="0.68"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="power.efficiency" valueReference="65" causality="parameter" variability="fixed"
      description="Motor and ESC efficiency, electrical to shaft power">
      <Real unit="1" min="1e-06" max="1" start="0.85"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="power.profile_fraction" valueReference="66" causality="parameter" variability="fixed"
      description="Profile power as a fraction of the ideal hover power">
      <Real unit="1" min="0" start="0.10"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="power.drag_area" valueReference="67" causality="parameter" variability="fixed"
      description="Equivalent flat-plate drag area of the airframe">
      <Real unit="m2" min="0" start="0.01"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="power.avionics" valueReference="68" causality="parameter" variability="fixed"
      description="Constant avionics power">
      <Real unit="W" min="0" start="5.0"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="pad.x" valueReference="69" causality="parameter" variability="fixed"
      description="Charging pad position, north">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="pad.y" valueReference="70" causality="parameter" variability="fixed"
      description="Charging pad position, east">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="pad.radius" valueReference="71" causality="parameter" variability="fixed"
      description="Charging pad radius">
      <Real unit="m" min="0" start="0.3"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="charge_time" valueReference="72" causality="parameter" variability="fixed"
      description="Time disarmed on the pad until the battery is restored">
      <Real unit="s" min="0" start="10.0"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="max_touchdown_speed" valueReference="73" causality="parameter" variability="fixed"
      description="Touchdown speed above which the vehicle crashes (a disarm at 5 cm drops it at about 1 m/s)">
      <Real unit="m/s" min="0" start="1.5"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="thrust.u_full" valueReference="74" causality="parameter" variability="fixed"
      description="U_L_full of the voltage thrust law; 0: the loaded voltage of a full internal battery at hover power">
      <Real unit="V" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="rotor.tip_speed" valueReference="75" causality="parameter" variability="fixed"
      description="Rotor tip speed, for the advance ratio of the profile power">
      <Real unit="m/s" min="1e-06" start="120.0"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="thrust.extra_loss" valueReference="76" causality="parameter" variability="tunable"
      description="A thrust loss on top of the battery's, lambda = (1 - loss) (1 - extra_loss): a damaged propeller, or a sudden effectiveness drop for tests (tunable)">
      <Real unit="1" min="0" max="0.99" start="0.0"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="battery.model" valueReference="77" causality="parameter" variability="fixed"
      description="Internal battery model: 0 rint (the paper's Rint battery, eqs. (2)-(8), battery.*), 1 thevenin (series resistance R0, one RC branch R1 C1, tabulated OCV(SOC): battery.thevenin.*; uses battery.capacity, battery.soe_init as the initial SOC and battery.discharge_factor)">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="battery.thevenin.R0" valueReference="78" causality="parameter" variability="fixed"
      description="Thevenin series resistance R0 (battery.model = 1); default 0.04 Ohm, the Rint battery.r0_init of the 4S 1500 mAh pack">
      <Real unit="Ohm" min="1e-06" start="0.04"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="battery.thevenin.R1" valueReference="79" causality="parameter" variability="fixed"
      description="Thevenin RC-branch resistance R1 (battery.model = 1); default 0.025 Ohm: the transient RC of Chen and Rincon-Mora (IEEE Trans. Energy Convers. 21(2), 2006) at mid SOC, R_TS / R_series = 0.627, times R0">
      <Real unit="Ohm" min="1e-06" start="0.025"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="battery.thevenin.C1" valueReference="80" causality="parameter" variability="fixed"
      description="Thevenin RC-branch capacitance C1 (battery.model = 1); default 1300 F: R1 C1 = 32.5 s, the time constant R_TS C_TS = 32.9 s of Chen and Rincon-Mora (2006) at mid SOC; R1 C1 must be at least step_max">
      <Real unit="F" min="1e-06" start="1300.0"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="battery.thevenin.ocv_table" valueReference="81" causality="parameter" variability="fixed"
      description="Thevenin OCV(SOC) table (battery.model = 1), linearly interpolated: a CSV file of 'soc,ocv' rows (SOC from 0 to 1, increasing; OCV in V, positive, not decreasing), a regular file of at most 16 MiB (path absolute or relative to the resources directory); empty: the built-in table, the default Rint curve 14.4 + 2.4 SOC - 2.4 exp(-10 SOC) V at 13 points (16.8 V full, 12.0 V empty)">
      <String start=""/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <!-- Outputs are computed in fmi2DoStep (and at initialization) only: none depends
         directly on an input set after the step, hence dependencies="". -->
    <Outputs>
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
    </Outputs>
    <!-- InitialUnknowns: what each output depends on in initialization mode (inputs and
         parameters), exactly as the model computes it; tests/initial_dependencies.rs
         measures it by perturbing every known and fails, printing this block, when it
         differs. -->
    <InitialUnknowns>
      <Unknown index="11" dependencies="40"/>
      <Unknown index="12" dependencies="41"/>
      <Unknown index="13" dependencies="42"/>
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
      <Unknown index="24" dependencies="1 5 10 38 39 42 43 46 47 48 52 53 54 55 56 60 62 63 64 65 66 68 74 76 77 78 81"/>
      <Unknown index="25" dependencies="1 5 10 38 39 42 43 46 47 48 52 53 54 55 56 60 62 63 64 65 66 68 74 76 77 78 81"/>
      <Unknown index="26" dependencies="1 5 10 38 39 42 43 46 47 48 52 53 54 55 56 60 62 63 64 65 66 68 74 76 77 78 81"/>
      <Unknown index="27" dependencies="1 5 10 38 39 42 43 46 47 48 52 53 54 55 56 60 62 63 64 65 66 68 74 76 77 78 81"/>
      <Unknown index="28" dependencies="10 46 60 77 81"/>
      <Unknown index="29" dependencies="10 46 60"/>
      <Unknown index="30" dependencies="1 5 9 38 39 42 43 46 47 48 52 53 54 55 56 60 62 63 64 65 66 68 74 76 77 78 81"/>
      <Unknown index="31" dependencies="9 46 52 53 54 55 60 77 81"/>
      <Unknown index="32" dependencies="1 5 9 10 38 39 42 43 46 47 48 52 53 54 55 56 60 62 63 64 65 66 68 74 76 77 78 81"/>
      <Unknown index="33" dependencies="46 56 78"/>
      <Unknown index="34" dependencies="42"/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
