<?xml version="1.0" encoding="UTF-8"?>
<!--
  The hopper carried rigidly on the tractor, the seeder towed.

  Where it mounts: a carried seed tank rides on the tractor's FRONT
  three-point linkage (a "front tank", feeding the drill through the air
  hoses), not behind: a full tank on the rear linkage with a drill towed
  behind it would unload the tractor's front axle. So the rigid mount joins
  tractor.D_hf (front linkage) to hopper.D_hr (the tank's mounting frame),
  and the drill hangs on tractor.D_hr with a ball hitch. The hopper is set up
  as a front tank (carried = true: no ground contact, held only through its
  D_hr port; 0.9 t empty, 2 t of product, centre of mass 1 m ahead of the
  mount).

  Placement: the tractor leads (first listed; a rigid mount makes one unit of
  two bodies), the tank and the drill are placed to close their hinges.

  Stability (docs/master.md): mount mu = 0.85 t (empty tank), c = 1e5:
  h < min(2c/k, 2 mu/c) = 17 ms; rotational J_red = 0.57 t m^2:
  h < min(2 c_rot/k_rot, 2 J/c_rot) = 10 ms; drawbar 36 ms.
-->
<layout name="hopper-on-tractor">
  <element name="tractor" fmu="../target/fmu/tractor.fmu"/>
  <element name="hopper" fmu="../target/fmu/hopper.fmu">
    <param name="carried" value="true"/>
    <param name="mass" value="900"/>
    <param name="product_mass0" value="2000"/>
    <param name="product_capacity" value="2000"/>
    <param name="Jxx" value="600"/>
    <param name="Jyy" value="700"/>
    <param name="Jzz" value="800"/>
    <param name="D_hr.px" value="-1.0"/>
    <param name="tank.x" value="0"/>
    <param name="tank.z" value="0.3"/>
    <param name="tank.length" value="1.4"/>
    <param name="tank.width" value="2.2"/>
    <param name="tank.height" value="1.2"/>
  </element>
  <element name="seeder" fmu="../target/fmu/seeder.fmu"/>

  <hinge name="front_mount" kind="rigid" from="tractor.D_hf" to="hopper.D_hr"
         stiffness="1e7" damping="1e5" rot_stiffness="1e7" rot_damping="5e4"/>
  <hinge name="drawbar" kind="ball" from="tractor.D_hr" to="seeder.D_hf"
         stiffness="1e7" damping="2e5"/>

  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>

  <signal to="tractor.speed_ref" kind="ramp" t0="0" t1="4" v0="0" v1="2.8" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="60" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="*.x *.y *.z *.yaw *.pitch *.speed *.wheel[*].omega *.wheel[*].deflection
        tractor.drive_force hopper.product_mass seeder.seed_demand seeder.draft front_mount.* drawbar.*"/>
  </run>
</layout>
