<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 000, straight run of the JD 8345R + 1910 + 1895 unit (the paper's
  Figs. 4, 8 and 9): from rest up to 2.8 m/s (10 km/h) straight ahead, the
  drill's openers in the soil from 5 s, so the driven wheels carry traction.

      master run studies/seed000/straight-run.xml \
          --out results/seed000/straight-run.csv --plot results/seed000/straight-run

  Plots: com_x / com_y / com_z (Fig. 4, coordinates of the centres of mass),
  speeds, wheel_speeds (Fig. 8), tire_deflections and wheel_radii (Fig. 9),
  trajectories, hinge_forces. Default parameters of all three FMUs (seed
  000's machines, docs/machines.md); the 430 bu cart full. See docs/seed000.md.
-->
<layout name="seed000-straight-run">
  <element name="tractor" fmu="../../target/fmu/tractor.fmu">
    <param name="x0" value="0"/>
    <param name="y0" value="0"/>
    <param name="yaw0" value="0"/>
  </element>
  <!-- placed by the master so that every hinge closes at start -->
  <element name="hopper" fmu="../../target/fmu/hopper.fmu"/>
  <element name="seeder" fmu="../../target/fmu/seeder.fmu"/>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="hopper.D_hf"
         stiffness="1e7" damping="2e5"/>
  <hinge name="cart_hitch" kind="ball" from="hopper.D_hr" to="seeder.D_hf"
         stiffness="1e7" damping="2e5"/>
  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>

  <!-- the driver opens up to 10 km/h over 4 s; openers in at 5 s -->
  <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="
        tractor.x hopper.x seeder.x tractor.y hopper.y seeder.y tractor.z hopper.z seeder.z
        tractor.vx hopper.vx seeder.vx *.speed *.yaw *.pitch
        tractor.wheel[*].omega tractor.wheel[*].deflection tractor.wheel[*].r_dyn tractor.wheel[*].hub_height
        tractor.wheel[*].Fx tractor.wheel[*].Fz tractor.wheel[*].slip
        hopper.wheel[*].omega seeder.wheel[*].omega
        tractor.drive_force tractor.drive_power seeder.draft hopper.product_mass
        drawbar.* cart_hitch.*"/>
  </run>
</layout>
