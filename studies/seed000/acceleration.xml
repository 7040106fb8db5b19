<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 000, acceleration of the unit from rest to the agrotechnical speed
  2.8 m/s (10 km/h), the paper's Fig. 7: the driver sets 2.8 m/s at t = 1 s
  (a step of speed_ref) and the tractor's governor, limited by engine power
  and traction, brings the whole unit up to it. Openers raised (no draft),
  so the curve shows the drivetrain and the towed masses only.

      master run studies/seed000/acceleration.xml \
          --out results/seed000/acceleration.csv --plot results/seed000/acceleration

  Plots: speeds (Fig. 7), wheel_speeds, tire_deflections, wheel_radii,
  hinge_forces, com_x ... See docs/seed000.md.
-->
<layout name="seed000-acceleration">
  <element name="tractor" fmu="../../target/fmu/tractor.fmu">
    <param name="x0" value="0"/>
    <param name="y0" value="0"/>
    <param name="yaw0" value="0"/>
  </element>
  <element name="hopper" fmu="../../target/fmu/hopper.fmu"/>
  <element name="seeder" fmu="../../target/fmu/seeder.fmu"/>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="hopper.D_hf"
         stiffness="1e7" damping="2e5"/>
  <hinge name="cart_hitch" kind="ball" from="hopper.D_hr" to="seeder.D_hf"
         stiffness="1e7" damping="2e5"/>

  <signal to="tractor.speed_ref" kind="step" t0="1" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="seeder.lowered" kind="constant" value="0"/>
  <signal to="hopper.seed_outflow" kind="constant" value="0" unit="kg/s"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="
        tractor.x hopper.x seeder.x tractor.vx hopper.vx seeder.vx *.speed
        tractor.speed_ref tractor.drive_force tractor.drive_power
        tractor.wheel[*].omega tractor.wheel[*].slip tractor.wheel[*].deflection
        drawbar.* cart_hitch.*"/>
  </run>
</layout>
