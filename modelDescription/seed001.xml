<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Seed 001 linear plane-parallel model (Bulgakov et al. 2017)" guid="{659d50ff-4555-5217-9998-9456a7138656}" description="Seed 001's linearised plane-parallel model of tractor + fertiliser distributor + trailing arm + grain drill: generalised coordinates y1, beta1...beta4, coefficients A_ij of its eq. (15) from named parameters, input steer (alpha), output yaw (beta1)" author="sowing-unit-fmi contributors" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi2 export layer (Rust)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="seed001" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Events of the model (e.g. a hopper running empty)"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error"/>
    <Category name="logAll" description="Everything, including each call"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="100" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="f" valueReference="0" description=" rolling resistance coefficient f of every member's running gear (0.10 firm ... 0.16 loose soil)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.12" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="m1" valueReference="1" description=" m1: mass of the tractor [E: class 1.4 wheeled tractor in working order]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="3900" min="1" max="100000"/>
    </ScalarVariable>
    <ScalarVariable name="J1" valueReference="2" description=" J1: yaw inertia of the tractor about its centre of mass [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="5500" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="a1" valueReference="3" description=" a1: tractor centre of mass to its front (steered) axle [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.47" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="l1" valueReference="4" description=" l1: tractor front axle to its hitch point O2; l1 - a1 is the lever of the hitch about the centre of mass [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="3" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="G1f" valueReference="5" description=" G1f: load on the tractor's front axle (F'rf1 = f G1f is the rolling resistance of the steered wheels) [E: 40 % of m1 g]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="15303.6" min="0" max="10000000"/>
    </ScalarVariable>
    <ScalarVariable name="h1" valueReference="6" description=" h1: lever of the lateral soil reaction of the tractor's front axle about its centre of mass (in M_C1) [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.47" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="h2" valueReference="7" description=" h2: lever of the lateral soil reaction of the tractor's rear axle about its centre of mass (in M_C1) [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.98" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="m2" valueReference="8" description=" m2: mass of the fertiliser distributor, loaded [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="1500" min="0" max="100000"/>
    </ScalarVariable>
    <ScalarVariable name="J2" valueReference="9" description=" J2: yaw inertia of the distributor about its centre of mass [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="1900" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="a2" valueReference="10" description=" a2: distributor's hitch point O2 to its centre of mass (seed 001 varies 1.15 ... 3.15 m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.15" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="l2" valueReference="11" description=" l2: distributor's hitch point O2 to its rear joint O3 (seed 001 varies 2.15 ... 4.15 m)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="3.15" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="h3" valueReference="12" description=" h3: lever of the distributor's lateral soil reaction about O2 (in M_O2) [E: at its axle, close to the centre of mass]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.15" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="R2" valueReference="13" description=" R2: working resistance of the distributor's fertiliser coulters, along its axis [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="2400" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="m3" valueReference="14" description=" m3: mass of the trailing arm (0 in the paper's study)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="0" min="0" max="100000"/>
    </ScalarVariable>
    <ScalarVariable name="J3" valueReference="15" description=" J3: yaw inertia of the trailing arm about its centre of mass (0 in the paper's study)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="a3" valueReference="16" description=" a3: trailing arm's front joint O3 to its centre of mass (0 in the paper's study)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="l3" valueReference="17" description=" l3: trailing arm's front joint O3 to its rear joint O4 (0 in the paper's study)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="m4" valueReference="18" description=" m4: mass of the grain drill, loaded [E: 3.6 m drill]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="1800" min="0" max="100000"/>
    </ScalarVariable>
    <ScalarVariable name="J4" valueReference="19" description=" J4: yaw inertia of the drill about its centre of mass [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="2800" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="a4" valueReference="20" description=" a4: drill's hitch point O4 to its centre of mass [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.15" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="l4" valueReference="21" description=" l4: lever of the drill's lateral soil reaction about O4 (M_O4 = F_delta4 l4) [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.6" min="0" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="R4" valueReference="22" description=" R4: working resistance of the drill's openers, along its axis [E]" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="2400" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="steer_at_axle" valueReference="23" description="apply the steering force at the front axle (a1 ahead of the centre of mass) with the sign of the steered wheels' rolling resistance, -F'rf1 alpha, and its yaw moment; false: as the paper, F'rf1 alpha in the y1 equation only" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="max_step" valueReference="24" description="largest internal RK4 step (the fastest natural frequency is ~2 rad/s)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.01" min="0.000001" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="steer" valueReference="25" description="alpha: angle of the tractor's front wheels (linear model: keep it small)" causality="input" variability="continuous">
      <Real unit="rad" start="0" min="-0.7" max="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="F_delta1f" valueReference="26" description="lateral soil reaction on the tractor's front axle, +y (the paper's F'_delta1)" causality="input" variability="continuous">
      <Real unit="N" start="0" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="F_delta1" valueReference="27" description="lateral soil reaction on the tractor's rear axle, +y" causality="input" variability="continuous">
      <Real unit="N" start="0" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="F_delta2" valueReference="28" description="lateral soil reaction on the distributor, h3 behind O2, +y" causality="input" variability="continuous">
      <Real unit="N" start="0" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="F_delta4" valueReference="29" description="lateral soil reaction on the drill, l4 behind O4, +y" causality="input" variability="continuous">
      <Real unit="N" start="0" min="-1000000" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="y1" valueReference="30" description="y1: lateral position of the tractor's centre of mass" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="yaw" valueReference="31" description="beta1: heading of the tractor" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="beta2" valueReference="32" description="beta2: angle of the fertiliser distributor to the x axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="beta3" valueReference="33" description="beta3: angle of the trailing arm to the x axis (0 while the arm has no length, mass or inertia)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="beta4" valueReference="34" description="beta4: angle of the grain drill to the x axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="y1_rate" valueReference="35" description="dy1/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate" valueReference="36" description="dbeta1/dt: yaw rate of the tractor" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="beta2_rate" valueReference="37" description="dbeta2/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="beta3_rate" valueReference="38" description="dbeta3/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="beta4_rate" valueReference="39" description="dbeta4/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="Fk1" valueReference="40" description="Fk1: the tractor's thrust in steady motion (B1 = 0: every rolling and working resistance)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="steer_force" valueReference="41" description="the steering force on the tractor, F'rf1 alpha (or -F'rf1 alpha at the front axle)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
