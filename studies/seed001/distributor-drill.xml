<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 001's combined unit for its controllability study (docs/seed001.md):
  tractor -> fertiliser distributor -> trailing arm -> grain drill, at
  2.8 m/s with the drill's openers in, steering held at 0 (`master freqresp`
  replaces that signal with the harmonic one).

  The same machines as layouts/seed001-distributor-drill.xml (estimates, see
  docs/machines.md), with the distributor's hitch geometry set to the study's
  baseline in seed 001's terms:
    alpha2 = distance hitch point -> centre of mass of the distributor
           = distributor.D_hf.px                          = 2.15 m
    l2     = distributor's hitch frame, front hitch -> rear hitch (the
             trailing arm's joint)
           = distributor.D_hf.px - distributor.D_hr.px   = 4.15 m
  and the rolling resistance f on every element = 0.14 (sown soil).
  The studies change these with `master freqresp ... -\-set` (see the doc).
-->
<layout name="seed001-study">
  <element name="tractor" fmu="../../target/fmu/tractor.fmu">
    <param name="ground.f" value="0.14"/>
  </element>
  <element name="distributor" fmu="../../target/fmu/hopper.fmu">
    <param name="mass" value="2500"/>
    <param name="product_mass0" value="3000"/>
    <param name="product_capacity" value="3000"/>
    <param name="D_hf.px" value="2.15"/>
    <param name="D_hr.px" value="-2.0"/>
    <param name="ground.f" value="0.14"/>
  </element>
  <element name="drill" fmu="../../target/fmu/seeder.fmu">
    <param name="mass" value="3200"/>
    <param name="working_width" value="6"/>
    <param name="rows" value="40"/>
    <param name="seeding_rate" value="200"/>
    <param name="D_hf.px" value="5.5"/>
    <param name="ground.f" value="0.14"/>
  </element>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="distributor.D_hf"
         stiffness="1e7" damping="2e5"/>
  <hinge name="trailing_arm" kind="ball" from="distributor.D_hr" to="drill.D_hf"
         stiffness="1e7" damping="2e5"/>

  <connect from="drill.seed_demand" to="distributor.seed_outflow"/>

  <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="drill.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="tractor.steer *.x *.y *.yaw *.speed drawbar.* trailing_arm.*"/>
  </run>
</layout>
