<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 000's unit: John Deere 8345R tractor -> 1910 air cart (hopper) -> 1895
  drill (seeder), the hopper between. The default layout (`master bench`).

  Hinges: ball hitches (force only). k = 1e7 N/m opens a hitch by 1 mm
  per 10 kN; c = 2e5 N s/m. Explicit-coupling stability limit
  h < min(2c/k, 2 mu/c) = min(40 ms, 37 ms) for tractor-hopper (mu = 3.7 t,
  empty hopper), see docs/master.md; at h = 1 ms the margin is ~37x.
-->
<layout name="tractor-hopper-seeder">
  <element name="tractor" fmu="../target/fmu/tractor.fmu">
    <param name="x0" value="0"/>
    <param name="y0" value="0"/>
    <param name="yaw0" value="0"/>
  </element>
  <!-- x0, y0 (and yaw0) of the followers are set by the master so that
       every hinge closes at start -->
  <element name="hopper" fmu="../target/fmu/hopper.fmu"/>
  <element name="seeder" fmu="../target/fmu/seeder.fmu"/>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="hopper.D_hf"
         stiffness="1e7" damping="2e5"/>
  <hinge name="cart_hitch" kind="ball" from="hopper.D_hr" to="seeder.D_hf"
         stiffness="1e7" damping="2e5"/>

  <!-- the drill's seed flow empties the cart -->
  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>

  <!-- up to 2.8 m/s (10 km/h) in 4 s, straight ahead; openers in at 5 s -->
  <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="*.x *.y *.z *.yaw *.speed *.wheel[*].omega *.wheel[*].deflection
        tractor.drive_force hopper.product_mass seeder.seed_demand seeder.draft drawbar.* cart_hitch.*"/>
  </run>
</layout>
