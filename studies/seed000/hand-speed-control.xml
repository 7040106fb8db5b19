<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 000, "a driver holding constant speed by hand" (the paper's Fig. 6):
  the speed command is 2.8 m/s with a slow harmonic correction,

      speed_ref = 2.8 + 0.05 sin(2 pi 0.1 (t - 40))   m/s, from t = 40 s

  (2.8 m/s from t = 0 before: the unit starts from rest, openers in at 5 s,
  and has settled by 40 s). Why these numbers:
  - 0.1 Hz (a 10 s period): a driver nudging the hand throttle as he watches
    the speedometer corrects over several seconds, not faster; it is near
    the unit's own speed loop (governor: PI on the rear rim speed, kp 6 /
    ki 4 per tractor mass, plus a ground-speed slip trim of 0.3 1/s, on
    ~56 t of moving mass: resonance at ~0.12 Hz), so the elements follow the
    command with gain 1.2 and a lag of 23 deg.
  - 0.05 m/s (+-0.18 km/h, 1.8 % of the speed): at 2.8 m/s with the openers
    in, the tractor already delivers ~207 kW of the 218 kW available at the
    axles (0.85 x 257 kW), the speed swings 1.2 times the command, and each
    m/s of speed swing costs ~150 kW of power swing at 0.1 Hz (inertia and
    draft), so about 0.066 m/s is the most the engine can follow; beyond,
    the peaks hit the power limit and clip (0.07 m/s: residual of the
    fitted sine 0.75 %; 0.08 m/s: 3.0 %). At 0.05 m/s the peak power is
    215.5 kW and the response a clean sine (residual 0.23 %).
  The test (master/tests/seed000.rs) fits a sine to each element's speed and
  compares amplitude and phase with the linear speed loop; docs/seed000.md
  reports the numbers.

      master run studies/seed000/hand-speed-control.xml \
          --out results/seed000/hand-speed-control.csv --plot results/seed000/hand-speed-control

  Plots: speeds (Fig. 6), wheel_speeds, hinge_forces, ...
-->
<layout name="seed000-hand-speed-control">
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
  <connect from="seeder.seed_demand" to="hopper.seed_outflow"/>

  <signal to="tractor.speed_ref" kind="sine" offset="2.8" amplitude="0.05" frequency="0.1"
          t0="40" unit="m/s"/>
  <signal to="tractor.steer" kind="constant" value="0" unit="rad"/>
  <signal to="seeder.lowered" kind="step" t0="5" v0="0" v1="1"/>

  <run start="0" stop="120" step="0.001" algorithm="jacobi">
    <record interval="0.01" variables="
        tractor.x hopper.x seeder.x tractor.vx hopper.vx seeder.vx *.speed
        tractor.speed_ref tractor.drive_force tractor.drive_power seeder.draft
        *.wheel[*].omega tractor.wheel[*].deflection tractor.wheel[*].Fz
        tractor.wheel[*].slip hopper.product_mass drawbar.* cart_hitch.*"/>
  </run>
</layout>
