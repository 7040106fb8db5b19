<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Hopper (John Deere 1910 air cart, 430 bu)" guid="{b9f9f8cb-c4a7-5a37-90ad-ebeef56849c9}" description="Seed and fertiliser hopper (air cart) of a combined sowing unit: 6-DOF body on four tires (front casters; axle_f.present=false for a single-axle cart), product mass that leaves as seed_outflow, hinge ports D_hf / D_hr, carried option" author="sowing-unit-fmi contributors" version="0.1.0" license="MIT OR Apache-2.0" generationTool="fmi2 export layer (Rust)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="hopper" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="1/rad">
      <BaseUnit rad="-1"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="kg/s">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Events of the model (e.g. a hopper running empty)"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error"/>
    <Category name="logAll" description="Everything, including each call"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="30" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="x0" valueReference="0" description="initial X of the centre of mass of cart + product (world)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y0" valueReference="1" description="initial Y of the centre of mass of cart + product (world)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="yaw0" valueReference="2" description="initial heading" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v0" valueReference="3" description="initial forward speed (0 = at rest)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0" min="-20" max="20"/>
    </ScalarVariable>
    <ScalarVariable name="mass" valueReference="4" description="empty cart mass, without product (total mass = mass + product_mass)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="4876" min="1" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="Jxx" valueReference="5" description="inertia tensor of the empty cart about its own centre of mass, body axes (the product's is added)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="6700" min="0.001" max="100000000"/>
    </ScalarVariable>
    <ScalarVariable name="Jyy" valueReference="6" description="inertia tensor of the empty cart about its own centre of mass, body axes (the product's is added)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="17000" min="0.001" max="100000000"/>
    </ScalarVariable>
    <ScalarVariable name="Jzz" valueReference="7" description="inertia tensor of the empty cart about its own centre of mass, body axes (the product's is added)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="19000" min="0.001" max="100000000"/>
    </ScalarVariable>
    <ScalarVariable name="Jxz" valueReference="8" description="inertia tensor of the empty cart about its own centre of mass, body axes (the product's is added)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="0" min="-100000000" max="100000000"/>
    </ScalarVariable>
    <ScalarVariable name="h_cg" valueReference="9" description="height of the empty cart's centre of mass (the body reference point) over the ground with unloaded tires; carried: initial height of the centre of mass of cart + product" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.3" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="axle_f.x" valueReference="10" description="axle position along body x from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="axle_r.x" valueReference="11" description="axle position along body x from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="-1.8" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="axle_f.track" valueReference="12" description="track width" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="3" min="0.1" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="axle_r.track" valueReference="13" description="track width" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="3" min="0.1" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="axle_f.present" valueReference="14" description="the machine has its front axle (false: a single-axle machine whose hitch carries the other end; that axle's wheels report zeros)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="axle_r.present" valueReference="15" description="the machine has its rear axle (false: a single-axle machine whose hitch carries the other end; that axle's wheels report zeros)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.radius" valueReference="16" description="front tires: free radius R0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.62" min="0.05" max="3"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.width" valueReference="17" description="front tires: section width b" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.55" min="0.01" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.section_height" valueReference="18" description="front tires: section height h" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.4" min="0.01" max="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.stiffness" valueReference="19" description="front tires: radial stiffness k (rolling)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="700000" min="1" max="100000000"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.damping" valueReference="20" description="front tires: radial damping c" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="3000" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.spin_inertia" valueReference="21" description="front tires: spin inertia of wheel and tire" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="15" min="0.001" max="10000"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.cornering" valueReference="22" description="front tires: cornering stiffness per unit load C_alpha/Fz (0 = caster)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/rad" start="0" min="0" max="50"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.lateral_friction" valueReference="23" description="front tires: peak lateral friction coefficient" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" min="0.01" max="3"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.relaxation_long" valueReference="24" description="front tires: longitudinal relaxation length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.5" min="0.01" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.relaxation_lat" valueReference="25" description="front tires: lateral relaxation length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.6" min="0.01" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="tire_f.transient_damping" valueReference="26" description="front tires: damping ratio of the tread transients" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.radius" valueReference="27" description="rear tires: free radius R0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.926" min="0.05" max="3"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.width" valueReference="28" description="rear tires: section width b" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.8" min="0.01" max="2"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.section_height" valueReference="29" description="rear tires: section height h" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.52" min="0.01" max="1.5"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.stiffness" valueReference="30" description="rear tires: radial stiffness k (rolling)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="800000" min="1" max="100000000"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.damping" valueReference="31" description="rear tires: radial damping c" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="4000" min="0" max="1000000"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.spin_inertia" valueReference="32" description="rear tires: spin inertia of wheel and tire" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" start="60" min="0.001" max="10000"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.cornering" valueReference="33" description="rear tires: cornering stiffness per unit load C_alpha/Fz (0 = caster)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/rad" start="5" min="0" max="50"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.lateral_friction" valueReference="34" description="rear tires: peak lateral friction coefficient" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" min="0.01" max="3"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.relaxation_long" valueReference="35" description="rear tires: longitudinal relaxation length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.5" min="0.01" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.relaxation_lat" valueReference="36" description="rear tires: lateral relaxation length" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.6" min="0.01" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="tire_r.transient_damping" valueReference="37" description="rear tires: damping ratio of the tread transients" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.3" min="0" max="10"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.px" valueReference="38" description="hinge point in the body frame, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="4.6" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.py" valueReference="39" description="hinge point in the body frame, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.pz" valueReference="40" description="hinge point in the body frame, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="-0.835" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.px" valueReference="41" description="hinge point in the body frame, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="-3" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.py" valueReference="42" description="hinge point in the body frame, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.pz" valueReference="43" description="hinge point in the body frame, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="-0.79" min="-30" max="30"/>
    </ScalarVariable>
    <ScalarVariable name="body.length" valueReference="44" description="body length (body x): a box centred at the centre of mass, drawn by the 3D playback (not used by the dynamics)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="6" min="0" max="60"/>
    </ScalarVariable>
    <ScalarVariable name="body.width" valueReference="45" description="body width (body y): a box centred at the centre of mass, drawn by the 3D playback (not used by the dynamics)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.2" min="0" max="60"/>
    </ScalarVariable>
    <ScalarVariable name="body.height" valueReference="46" description="body height (body z): a box centred at the centre of mass, drawn by the 3D playback (not used by the dynamics)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.5" min="0" max="60"/>
    </ScalarVariable>
    <ScalarVariable name="ground.f" valueReference="47" description="rolling resistance coefficient f (0.10 firm ... 0.16 loose soil)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1" min="0" max="1"/>
    </ScalarVariable>
    <ScalarVariable name="ground.cone_index" valueReference="48" description="soil cone index CI (Brixius mobility number)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" start="1000000" min="1000"/>
    </ScalarVariable>
    <ScalarVariable name="ground.amplitude" valueReference="49" description="amplitude of the field micro-profile (0 = flat)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0" min="0" max="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="ground.wavelength" valueReference="50" description="wavelength of the field micro-profile" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="5" min="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="max_step" valueReference="51" description="largest internal RK4 step" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" start="0.001" min="0.000001" max="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.Fx" valueReference="52" description="force applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.Fy" valueReference="53" description="force applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.Fz" valueReference="54" description="force applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.Mx" valueReference="55" description="moment applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.My" valueReference="56" description="moment applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.Mz" valueReference="57" description="moment applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.Fx" valueReference="58" description="force applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.Fy" valueReference="59" description="force applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.Fz" valueReference="60" description="force applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.Mx" valueReference="61" description="moment applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.My" valueReference="62" description="moment applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.Mz" valueReference="63" description="moment applied to this body at the hinge (world)" causality="input" variability="continuous">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="64" description="centre of mass of cart + product X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="65" description="centre of mass of cart + product Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="z" valueReference="66" description="centre of mass of cart + product Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="vx" valueReference="67" description="velocity of the centre of mass X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="vy" valueReference="68" description="velocity of the centre of mass Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="vz" valueReference="69" description="velocity of the centre of mass Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="roll" valueReference="70" description="roll angle alpha (Z-Y-X)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="pitch" valueReference="71" description="pitch angle beta (Z-Y-X)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="yaw" valueReference="72" description="yaw angle gamma (Z-Y-X), continuous across +-pi" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="yaw_rate" valueReference="73" description="angular velocity about world Z" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="speed" valueReference="74" description="forward speed along the heading" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="lateral_speed" valueReference="75" description="speed across the heading (positive to the left)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.x" valueReference="76" description="hinge point position X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.y" valueReference="77" description="hinge point position Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.z" valueReference="78" description="hinge point position Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.vx" valueReference="79" description="hinge point velocity X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.vy" valueReference="80" description="hinge point velocity Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.vz" valueReference="81" description="hinge point velocity Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.qw" valueReference="82" description="hinge point body orientation quaternion, scalar part" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.qx" valueReference="83" description="hinge point body orientation quaternion, x" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.qy" valueReference="84" description="hinge point body orientation quaternion, y" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.qz" valueReference="85" description="hinge point body orientation quaternion, z" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.wx" valueReference="86" description="hinge point body angular velocity X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.wy" valueReference="87" description="hinge point body angular velocity Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hf.wz" valueReference="88" description="hinge point body angular velocity Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.x" valueReference="89" description="hinge point position X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.y" valueReference="90" description="hinge point position Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.z" valueReference="91" description="hinge point position Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.vx" valueReference="92" description="hinge point velocity X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.vy" valueReference="93" description="hinge point velocity Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.vz" valueReference="94" description="hinge point velocity Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.qw" valueReference="95" description="hinge point body orientation quaternion, scalar part" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.qx" valueReference="96" description="hinge point body orientation quaternion, x" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.qy" valueReference="97" description="hinge point body orientation quaternion, y" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.qz" valueReference="98" description="hinge point body orientation quaternion, z" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.wx" valueReference="99" description="hinge point body angular velocity X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.wy" valueReference="100" description="hinge point body angular velocity Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="D_hr.wz" valueReference="101" description="hinge point body angular velocity Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].omega" valueReference="102" description="front left wheel: spin rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].deflection" valueReference="103" description="front left wheel: radial tire deflection delta" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].r_dyn" valueReference="104" description="front left wheel: rolling radius R0 - delta/3: ground speed over spin rate at zero slip; also the lever of the traction about the axle" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].hub_height" valueReference="105" description="front left wheel: hub centre above the ground, R0 - delta while in contact (seed 000's dynamic radius); the side and normal forces act there" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].Fx" valueReference="106" description="front left wheel: longitudinal ground force (traction + rolling resistance)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].Fy" valueReference="107" description="front left wheel: lateral ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].Fz" valueReference="108" description="front left wheel: normal ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].slip" valueReference="109" description="front left wheel: traction slip 1 - v/(omega r_dyn)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].steer" valueReference="110" description="front left wheel: steer angle about the body z axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].x" valueReference="111" description="front left wheel: hub centre X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].y" valueReference="112" description="front left wheel: hub centre Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[1].z" valueReference="113" description="front left wheel: hub centre Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].omega" valueReference="114" description="front right wheel: spin rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].deflection" valueReference="115" description="front right wheel: radial tire deflection delta" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].r_dyn" valueReference="116" description="front right wheel: rolling radius R0 - delta/3: ground speed over spin rate at zero slip; also the lever of the traction about the axle" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].hub_height" valueReference="117" description="front right wheel: hub centre above the ground, R0 - delta while in contact (seed 000's dynamic radius); the side and normal forces act there" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].Fx" valueReference="118" description="front right wheel: longitudinal ground force (traction + rolling resistance)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].Fy" valueReference="119" description="front right wheel: lateral ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].Fz" valueReference="120" description="front right wheel: normal ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].slip" valueReference="121" description="front right wheel: traction slip 1 - v/(omega r_dyn)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].steer" valueReference="122" description="front right wheel: steer angle about the body z axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].x" valueReference="123" description="front right wheel: hub centre X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].y" valueReference="124" description="front right wheel: hub centre Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[2].z" valueReference="125" description="front right wheel: hub centre Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].omega" valueReference="126" description="rear left wheel: spin rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].deflection" valueReference="127" description="rear left wheel: radial tire deflection delta" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].r_dyn" valueReference="128" description="rear left wheel: rolling radius R0 - delta/3: ground speed over spin rate at zero slip; also the lever of the traction about the axle" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].hub_height" valueReference="129" description="rear left wheel: hub centre above the ground, R0 - delta while in contact (seed 000's dynamic radius); the side and normal forces act there" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].Fx" valueReference="130" description="rear left wheel: longitudinal ground force (traction + rolling resistance)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].Fy" valueReference="131" description="rear left wheel: lateral ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].Fz" valueReference="132" description="rear left wheel: normal ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].slip" valueReference="133" description="rear left wheel: traction slip 1 - v/(omega r_dyn)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].steer" valueReference="134" description="rear left wheel: steer angle about the body z axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].x" valueReference="135" description="rear left wheel: hub centre X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].y" valueReference="136" description="rear left wheel: hub centre Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[3].z" valueReference="137" description="rear left wheel: hub centre Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].omega" valueReference="138" description="rear right wheel: spin rate" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].deflection" valueReference="139" description="rear right wheel: radial tire deflection delta" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].r_dyn" valueReference="140" description="rear right wheel: rolling radius R0 - delta/3: ground speed over spin rate at zero slip; also the lever of the traction about the axle" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].hub_height" valueReference="141" description="rear right wheel: hub centre above the ground, R0 - delta while in contact (seed 000's dynamic radius); the side and normal forces act there" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].Fx" valueReference="142" description="rear right wheel: longitudinal ground force (traction + rolling resistance)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].Fy" valueReference="143" description="rear right wheel: lateral ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].Fz" valueReference="144" description="rear right wheel: normal ground force" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].slip" valueReference="145" description="rear right wheel: traction slip 1 - v/(omega r_dyn)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].steer" valueReference="146" description="rear right wheel: steer angle about the body z axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].x" valueReference="147" description="rear right wheel: hub centre X (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].y" valueReference="148" description="rear right wheel: hub centre Y (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="wheel[4].z" valueReference="149" description="rear right wheel: hub centre Z (world)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="product_mass0" valueReference="150" description="initial product mass (default: 430 bu cart full of grain + fertiliser, 18738 - 4876 kg)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="13862" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="product_capacity" valueReference="151" description="product mass that fills the tank box" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" start="13862" min="1"/>
    </ScalarVariable>
    <ScalarVariable name="tank.x" valueReference="152" description="centre of the product tank along body x, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="-0.5"/>
    </ScalarVariable>
    <ScalarVariable name="tank.y" valueReference="153" description="centre of the product tank along body y, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="tank.z" valueReference="154" description="centre of the product tank along body z, from the empty cart's centre of mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0.9"/>
    </ScalarVariable>
    <ScalarVariable name="tank.length" valueReference="155" description="product box length (body x)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="3.2" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="tank.width" valueReference="156" description="product box width (body y)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="2.9" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="tank.height" valueReference="157" description="product box height when full (body z)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="1.65" min="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="carried" valueReference="158" description="rides rigidly on another element: no ground contact, held only through a hinge port" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="seed_outflow" valueReference="159" description="product leaving the hopper (wire the seeder's seed_demand here)" causality="input" variability="continuous">
      <Real unit="kg/s" start="0" min="0"/>
    </ScalarVariable>
    <ScalarVariable name="product_mass" valueReference="160" description="product left in the hopper" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="total_mass" valueReference="161" description="mass of cart + product" causality="output" variability="continuous" initial="calculated">
      <Real unit="kg"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
      <Unknown index="111"/>
      <Unknown index="112"/>
      <Unknown index="113"/>
      <Unknown index="114"/>
      <Unknown index="115"/>
      <Unknown index="116"/>
      <Unknown index="117"/>
      <Unknown index="118"/>
      <Unknown index="119"/>
      <Unknown index="120"/>
      <Unknown index="121"/>
      <Unknown index="122"/>
      <Unknown index="123"/>
      <Unknown index="124"/>
      <Unknown index="125"/>
      <Unknown index="126"/>
      <Unknown index="127"/>
      <Unknown index="128"/>
      <Unknown index="129"/>
      <Unknown index="130"/>
      <Unknown index="131"/>
      <Unknown index="132"/>
      <Unknown index="133"/>
      <Unknown index="134"/>
      <Unknown index="135"/>
      <Unknown index="136"/>
      <Unknown index="137"/>
      <Unknown index="138"/>
      <Unknown index="139"/>
      <Unknown index="140"/>
      <Unknown index="141"/>
      <Unknown index="142"/>
      <Unknown index="143"/>
      <Unknown index="144"/>
      <Unknown index="145"/>
      <Unknown index="146"/>
      <Unknown index="147"/>
      <Unknown index="148"/>
      <Unknown index="149"/>
      <Unknown index="150"/>
      <Unknown index="161"/>
      <Unknown index="162"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
      <Unknown index="105"/>
      <Unknown index="106"/>
      <Unknown index="107"/>
      <Unknown index="108"/>
      <Unknown index="109"/>
      <Unknown index="110"/>
      <Unknown index="111"/>
      <Unknown index="112"/>
      <Unknown index="113"/>
      <Unknown index="114"/>
      <Unknown index="115"/>
      <Unknown index="116"/>
      <Unknown index="117"/>
      <Unknown index="118"/>
      <Unknown index="119"/>
      <Unknown index="120"/>
      <Unknown index="121"/>
      <Unknown index="122"/>
      <Unknown index="123"/>
      <Unknown index="124"/>
      <Unknown index="125"/>
      <Unknown index="126"/>
      <Unknown index="127"/>
      <Unknown index="128"/>
      <Unknown index="129"/>
      <Unknown index="130"/>
      <Unknown index="131"/>
      <Unknown index="132"/>
      <Unknown index="133"/>
      <Unknown index="134"/>
      <Unknown index="135"/>
      <Unknown index="136"/>
      <Unknown index="137"/>
      <Unknown index="138"/>
      <Unknown index="139"/>
      <Unknown index="140"/>
      <Unknown index="141"/>
      <Unknown index="142"/>
      <Unknown index="143"/>
      <Unknown index="144"/>
      <Unknown index="145"/>
      <Unknown index="146"/>
      <Unknown index="147"/>
      <Unknown index="148"/>
      <Unknown index="149"/>
      <Unknown index="150"/>
      <Unknown index="161"/>
      <Unknown index="162"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
