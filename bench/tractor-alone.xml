<?xml version="1.0" encoding="UTF-8"?>
<!-- The tractor alone, for comparing the master with fmpy on the same FMU
     (bench/fmpy_compare.py): 2.8 m/s straight, ten columns every step. -->
<layout name="tractor-alone">
  <element name="tractor" fmu="../target/fmu/tractor.fmu"/>
  <signal to="tractor.speed_ref" kind="constant" value="2.8" unit="m/s"/>
  <run start="0" stop="20" step="0.001" algorithm="jacobi">
    <record interval="0.001" variables="tractor.x tractor.y tractor.speed tractor.wheel[*].omega tractor.wheel[1].deflection tractor.wheel[3].deflection tractor.drive_force"/>
  </run>
</layout>
