<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 000's unit as the paper models it: the 1910 air cart on ONE axle
  (two wheels), towed between the 8345R and the 1895 drill. The paper's
  generalised coordinates give the cart two wheels (phi_k11, phi_k12 of the
  hopper); its front rests on the tractor's drawbar.

  Same FMUs as layouts/tractor-hopper-seeder.xml (the default, whose cart
  stands on its own two axles, front casters); the hopper is made a
  single-axle cart by its parameters:
  - axle_f.present = false: no front axle (wheel[1], wheel[2] report zeros);
  - axle_r.x = -0.9: the axle 0.53 m behind the centre of mass of the full
    cart (tank.x = -0.5 of 13.9 t of product puts it at -0.37 m), so the
    tongue carries ~9.6 % of the full cart's weight, 17.7 kN at rest,
    rising to ~16 % as the cart empties (its centre of mass moves forward).
    The 1910 tow-between's axle position is not published: [E].
  Placement sets the cart level at its axle's static deflection and moves
  the tongue (D_hf.pz) to the drawbar height; the drawbar then takes the
  tongue load within a few tenths of a second (the hitch spring sinks
  ~2 mm under it).
-->
<layout name="tractor-hopper-seeder-single-axle">
  <element name="tractor" fmu="../target/fmu/tractor.fmu">
    <param name="x0" value="0"/>
    <param name="y0" value="0"/>
    <param name="yaw0" value="0"/>
  </element>
  <element name="hopper" fmu="../target/fmu/hopper.fmu">
    <param name="axle_f.present" value="false"/>
    <param name="axle_r.x" value="-0.9"/>
  </element>
  <element name="seeder" fmu="../target/fmu/seeder.fmu"/>

  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="hopper.D_hf"
         stiffness="1e7" damping="2e5"/>
  <hinge name="cart_hitch" kind="ball" from="hopper.D_hr" to="seeder.D_hf"
         stiffness="1e7" damping="2e5"/>

  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>

  <!-- up to 2.8 m/s (10 km/h) in 4 s, straight ahead; openers in at 5 s -->
  <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="*.x *.y *.z *.yaw *.pitch *.speed *.wheel[*].omega *.wheel[*].deflection
        *.wheel[*].Fz tractor.wheel[*].hub_height tractor.drive_force hopper.product_mass hopper.total_mass
        seeder.seed_demand seeder.draft drawbar.* cart_hitch.*"/>
  </run>
</layout>
