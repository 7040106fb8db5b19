<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 001's combined unit: tractor -> fertiliser distributor -> (trailing
  arm) -> grain drill, on loose, sown soil (rolling resistance f = 0.14; seed
  001 gives 0.10 ... 0.16).

  The same FMUs as the other layouts: the hopper FMU is the fertiliser
  distributor (its product is fertiliser), the seeder FMU the grain drill,
  hitched through a trailing arm (a long front hitch: D_hf 5.5 m ahead of the
  drill's centre of mass). The machine figures are estimates for a
  distributor module and a 6 m drill, not sourced: see docs/machines.md.
  The drill's demand drives the distributor's outflow, as in every layout.

  Stability (docs/master.md): tractor-distributor mu = 2.2 t, distributor-
  drill mu = 1.4 t (empty distributor): h < min(2c/k, 2 mu/c) = 22 ms and
  14 ms with c = 2e5; margin 14x at 1 ms.
-->
<layout name="seed001-distributor-drill">
  <element name="tractor" fmu="../target/fmu/tractor.fmu">
    <param name="ground.f" value="0.14"/>
  </element>
  <element name="distributor" fmu="../target/fmu/hopper.fmu">
    <param name="mass" value="2500"/>
    <param name="product_mass0" value="3000"/>
    <param name="product_capacity" value="3000"/>
    <param name="D_hf.px" value="3.0"/>
    <param name="D_hr.px" value="-2.0"/>
    <param name="ground.f" value="0.14"/>
  </element>
  <element name="drill" fmu="../target/fmu/seeder.fmu">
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
    <record interval="0.01" variables="*.x *.y *.z *.yaw *.speed *.wheel[*].omega *.wheel[*].deflection
        tractor.drive_force distributor.product_mass drill.seed_demand drill.draft drawbar.* trailing_arm.*"/>
  </run>
</layout>
