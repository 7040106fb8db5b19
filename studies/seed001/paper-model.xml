<?xml version="1.0" encoding="UTF-8"?>
<!--
  Seed 001's own linear model (fmu-seed001) as a layout: one element,
  `paper`, with the paper's parameters (defaults: docs/seed001.md, the
  machines of a traction class 1.4 tractor). `master freqresp` drives
  paper.steer (the paper's alpha) and measures paper.yaw (its beta1):

    master freqresp studies/seed001/paper-model.xml -\-input paper.steer \
        -\-output paper.yaw -\-freq 0.1:0.6:0.05 -\-amplitude 0.01 \
        -\-set paper.f=0.10,0.12,0.14,0.16

  The model is linear (the amplitude does not matter) and has no speed.
-->
<layout name="seed001-paper-model">
  <element name="paper" fmu="../../target/fmu/seed001.fmu">
    <param name="f" value="0.12"/>
  </element>

  <signal to="paper.steer" kind="constant" value="0" unit="rad"/>

  <run start="0" stop="100" step="0.01" algorithm="jacobi">
    <record interval="0.05" variables="paper.steer paper.yaw paper.y1 paper.beta2 paper.beta4"/>
  </run>
</layout>
