<?xml version="1.0" encoding="UTF-8"?>
<!--
  The hopper towed behind the drill: tractor -> seeder -> hopper. Same three
  FMUs as tractor-hopper-seeder.xml; only the wiring differs. A gentle turn
  (0.05 rad front wheel angle) from 30 s on shows the off-tracking down the
  chain.

  Stability of the explicit hinge coupling (docs/master.md):
  tractor-seeder mu = 7.3 t, seeder-hopper mu = 3.6 t (empty hopper);
  h < min(2c/k, 2 mu/c) = 36 ms, margin ~36x at 1 ms.
-->
<layout name="tractor-seeder-hopper">
  <element name="tractor" fmu="../target/fmu/tractor.fmu"/>
  <element name="seeder" fmu="../target/fmu/seeder.fmu"/>
  <element name="hopper" fmu="../target/fmu/hopper.fmu"/>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="seeder.D_hf"
         stiffness="1e7" damping="2e5"/>
  <hinge name="drill_hitch" kind="ball" from="seeder.D_hr" to="hopper.D_hf"
         stiffness="1e7" damping="2e5"/>

  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>

  <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="step" t0="30" v0="0" v1="0.05" unit="rad"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="*.x *.y *.z *.yaw *.speed *.wheel[*].omega *.wheel[*].deflection
        tractor.drive_force hopper.product_mass seeder.seed_demand seeder.draft drawbar.* drill_hitch.*"/>
  </run>
</layout>
