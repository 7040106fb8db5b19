<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 001's unit co-simulated under the paper's assumptions
  (docs/seed001.md): the machines of its linear model (fmu-seed001's
  defaults: a traction class 1.4 tractor, a trailed fertiliser distributor
  with coulters, a 3.6 m grain drill; estimates [E]) as three 6-DOF FMUs,
  with what the paper leaves out switched off:
  - no cornering (side-slip) force on any tire: `tire_*.cornering` = 0;
  - no lateral soil reaction on the coulters or openers:
    `soil.lateral_coefficient` = 0;
  - an undriven front axle: `tractor.mfwd` = false (the steered wheels only
    roll, with rolling resistance f Fz, as the paper's F'rf1);
  - the trailing arm of zero length: the drill hitches at the distributor's
    rear joint (m3 = l3 = a3 = 0).
  What stays ours: rigid bodies in 3D on tire springs, slip with relaxation
  lengths, the governor holding 2.5 m/s, penalty hinges, the draft acting
  against the opener's velocity (the paper's R_i act along the member).

  The paper's symbols in this layout:
    m1, J1    tractor.mass, tractor.Jzz
    l1 - a1   -tractor.D_hr.px (centre of mass to hitch O2); a1 = tractor.axle_f.x
    G1f       load on tractor.axle_f: m1 g (-axle_r.x) / (axle_f.x - axle_r.x)
    m2, J2    distributor.mass, distributor.Jzz
    a2        distributor.D_hf.px
    l2        distributor.D_hf.px - distributor.D_hr.px
    R2        distributor.rows x distributor.draft.A
    m4, J4    drill.mass, drill.Jzz
    a4        drill.D_hf.px
    R4        drill.rows x drill.draft.A
    f         *.ground.f
  master/tests/seed001.rs checks that these equal the paper model's defaults.
  The distributor is the seeder FMU: fertiliser coulters are openers with a
  draft; its fertiliser is part of its mass (the paper does not follow it).

  Stability (docs/master.md): h < min(2c/k, 2 mu/c) = 10 ms for both hinges
  (k = 1e7, c = 5e4; reduced masses 1083 and 818 kg). The hinge damping is
  lower than in the other layouts because these bodies are light and their
  hitches long: the mass a hinge feels at a point 2 m from a light body's
  centre (pitch and yaw about it) is a few hundred kg, not the body's, and
  with c = 2e5 the rear joint diverges at alpha2 = 1.15 m, l2 = 3.15 m;
  with c = 5e4 every geometry of the studies runs (checked by sweeping
  distributor.D_hf.px 1.15 ... 3.15 and D_hr.px -2 ... 0).
-->
<layout name="seed001-paper-assumptions">
  <element name="tractor" fmu="../../target/fmu/tractor.fmu">
    <param name="mass" value="3900"/>
    <param name="Jxx" value="1500"/>
    <param name="Jyy" value="5000"/>
    <param name="Jzz" value="5500"/>
    <param name="h_cg" value="0.95"/>
    <param name="axle_f.x" value="1.47"/>
    <param name="axle_r.x" value="-0.98"/>
    <param name="axle_f.track" value="1.45"/>
    <param name="axle_r.track" value="1.6"/>
    <param name="tire_f.radius" value="0.51"/>
    <param name="tire_f.width" value="0.28"/>
    <param name="tire_f.section_height" value="0.25"/>
    <param name="tire_f.stiffness" value="250e3"/>
    <param name="tire_f.damping" value="1.5e3"/>
    <param name="tire_f.spin_inertia" value="3"/>
    <param name="tire_f.cornering" value="0"/>
    <param name="tire_r.radius" value="0.775"/>
    <param name="tire_r.width" value="0.39"/>
    <param name="tire_r.section_height" value="0.36"/>
    <param name="tire_r.stiffness" value="330e3"/>
    <param name="tire_r.damping" value="2.0e3"/>
    <param name="tire_r.spin_inertia" value="20"/>
    <param name="tire_r.cornering" value="0"/>
    <param name="D_hf.px" value="2.3"/>
    <param name="D_hf.pz" value="-0.5"/>
    <param name="D_hr.px" value="-1.53"/>
    <param name="D_hr.pz" value="-0.5"/>
    <param name="mfwd" value="false"/>
    <param name="engine_power" value="60e3"/>
    <param name="max_drive_force" value="30e3"/>
    <param name="drivetrain_inertia" value="800"/>
    <param name="v0" value="2.5"/>
    <param name="ground.f" value="0.12"/>
  </element>
  <element name="distributor" fmu="../../target/fmu/seeder.fmu">
    <param name="mass" value="1500"/>
    <param name="Jxx" value="800"/>
    <param name="Jyy" value="1200"/>
    <param name="Jzz" value="1900"/>
    <param name="h_cg" value="0.8"/>
    <param name="axle_f.x" value="0.6"/>
    <param name="axle_r.x" value="-0.6"/>
    <param name="axle_f.track" value="2.0"/>
    <param name="axle_r.track" value="2.0"/>
    <param name="tire_f.radius" value="0.4"/>
    <param name="tire_f.width" value="0.2"/>
    <param name="tire_f.section_height" value="0.15"/>
    <param name="tire_f.stiffness" value="150e3"/>
    <param name="tire_f.spin_inertia" value="1.5"/>
    <param name="tire_f.cornering" value="0"/>
    <param name="tire_r.radius" value="0.4"/>
    <param name="tire_r.width" value="0.2"/>
    <param name="tire_r.section_height" value="0.15"/>
    <param name="tire_r.stiffness" value="150e3"/>
    <param name="tire_r.spin_inertia" value="1.5"/>
    <param name="tire_r.cornering" value="0"/>
    <param name="D_hf.px" value="2.15"/>
    <param name="D_hf.pz" value="-0.36"/>
    <param name="D_hr.px" value="-1.0"/>
    <param name="D_hr.pz" value="-0.36"/>
    <param name="rows" value="6"/>
    <param name="draft.A" value="400"/>
    <param name="draft.B" value="0"/>
    <param name="draft.C" value="0"/>
    <param name="working_width" value="3.6"/>
    <param name="seeding_rate" value="0"/>
    <param name="opener.x" value="0"/>
    <param name="soil.lateral_coefficient" value="0"/>
    <param name="draft.along_axis" value="true"/>
    <param name="v0" value="2.5"/>
    <param name="ground.f" value="0.12"/>
  </element>
  <element name="drill" fmu="../../target/fmu/seeder.fmu">
    <param name="mass" value="1800"/>
    <param name="Jxx" value="2500"/>
    <param name="Jyy" value="700"/>
    <param name="Jzz" value="2800"/>
    <param name="h_cg" value="0.7"/>
    <param name="axle_f.x" value="0.5"/>
    <param name="axle_r.x" value="-0.5"/>
    <param name="axle_f.track" value="3.3"/>
    <param name="axle_r.track" value="3.3"/>
    <param name="tire_f.radius" value="0.35"/>
    <param name="tire_f.width" value="0.18"/>
    <param name="tire_f.section_height" value="0.14"/>
    <param name="tire_f.stiffness" value="150e3"/>
    <param name="tire_f.spin_inertia" value="1.2"/>
    <param name="tire_f.cornering" value="0"/>
    <param name="tire_r.radius" value="0.35"/>
    <param name="tire_r.width" value="0.18"/>
    <param name="tire_r.section_height" value="0.14"/>
    <param name="tire_r.stiffness" value="150e3"/>
    <param name="tire_r.spin_inertia" value="1.2"/>
    <param name="tire_r.cornering" value="0"/>
    <param name="D_hf.px" value="2.15"/>
    <param name="D_hf.pz" value="-0.255"/>
    <param name="D_hr.px" value="-1.0"/>
    <param name="rows" value="24"/>
    <param name="draft.A" value="100"/>
    <param name="draft.B" value="0"/>
    <param name="draft.C" value="0"/>
    <param name="working_width" value="3.6"/>
    <param name="opener.x" value="-0.45"/>
    <param name="soil.lateral_coefficient" value="0"/>
    <param name="draft.along_axis" value="true"/>
    <param name="v0" value="2.5"/>
    <param name="ground.f" value="0.12"/>
  </element>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="distributor.D_hf"
         stiffness="1e7" damping="5e4"/>
  <hinge name="rear_joint" kind="ball" from="distributor.D_hr" to="drill.D_hf"
         stiffness="1e7" damping="5e4"/>

  <signal to="tractor.speed_ref" kind="constant" value="2.5" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="distributor.lowered" kind="constant" value="true"/>
  <signal to="drill.lowered" kind="constant" value="true"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="tractor.steer *.x *.y *.yaw *.speed tractor.drive_force
        tractor.wheel[*].Fx tractor.wheel[*].Fz distributor.draft drill.draft drawbar.* rear_joint.*"/>
  </run>
</layout>
