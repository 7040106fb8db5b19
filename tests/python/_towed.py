"""Helpers for the fmpy tests of the towed elements (hopper, seeder).

A small co-simulation harness around fmpy's FMU2Slave: parameters and inputs
by name, fixed communication steps, and the two pulling experiments of the
issue (a constant force at D_hf, and a prescribed velocity through a stiff
spring-damper hitch).
"""

import shutil

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from conftest import fmu_file

GRAVITY = 9.81


def fmu_archive(identifier):
    """target/fmu/<identifier>.fmu, packaged from the current sources."""
    return str(fmu_file(identifier))


class Slave:
    """One FMU instance stepped by hand (use as a context manager)."""

    def __init__(self, identifier, params=(), logging=False):
        path = fmu_archive(identifier)
        md = read_model_description(path)
        self.vars = {v.name: v for v in md.modelVariables}
        self.unzipped = extract(path)
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=self.unzipped,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=identifier,
        )
        self.fmu.instantiate(loggingOn=logging)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in dict(params).items():
            self.set(name, value)
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)

    def start(self, name):
        return float(self.vars[name].start)

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def get(self, *names):
        values = self.fmu.getReal([self.vars[n].valueReference for n in names])
        return values[0] if len(names) == 1 else values

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def run(self, duration, h):
        for _ in range(int(round(duration / h))):
            self.step(h)

    def mass(self):
        """Mass the body integrates with (total_mass where the element has it)."""
        return self.get("total_mass") if "total_mass" in self.vars else self.start("mass")

    def effective_mass(self):
        """m + sum I_w / r_dyn^2: what a horizontal force accelerates on rolling wheels."""
        spin = 0.0
        for i, axle in ((1, "f"), (2, "f"), (3, "r"), (4, "r")):
            r = self.get(f"wheel[{i}].r_dyn")
            spin += self.start(f"tire_{axle}.spin_inertia") / r**2
        return self.mass() + spin


def assert_settles_on_its_tires(identifier, mass, params=()):
    """Settle 3 s at rest. Settled, Fz = k delta + c d(delta)/dt with
    d(delta)/dt ~ 0: each deflection is its load over the stiffness to 1e-6;
    the tires carry the whole weight m g to 1e-6 (residual motion)."""
    with Slave(identifier, params) as s:
        s.run(3.0, 0.01)
        deflection = np.array([s.get(f"wheel[{i}].deflection") for i in range(1, 5)])
        fz = np.array([s.get(f"wheel[{i}].Fz") for i in range(1, 5)])
        k = np.array([s.start(f"tire_{a}.stiffness") for a in "ffrr"])
        weight = s.mass() * GRAVITY
    assert weight == mass * GRAVITY
    np.testing.assert_allclose(deflection, fz / k, rtol=1e-6)
    assert abs(fz.sum() - weight) / weight < 1e-6


def assert_force_accelerates_it(identifier, force, params=(), t1=1.0, t2=3.0, h=0.01):
    """Constant horizontal force at D_hf from rest: a = (F - f m g) / m_eff with
    m_eff = m + sum I_w / r^2. Measured as the speed gained between t1 and t2,
    after the tire transients (relaxation lengths 0.5 m) have passed; 1 %
    covers the remaining tread transients (the load transfer to the rear
    axle does not change sum Fz, so not the rolling resistance)."""
    with Slave(identifier, dict(params, **{"D_hf.Fx": force})) as s:
        s.run(t1, h)
        v1 = s.get("speed")
        s.run(t2 - t1, h)
        v2 = s.get("speed")
        f = s.start("ground.f")
        expected = (force - f * s.mass() * GRAVITY) / s.effective_mass()
    measured = (v2 - v1) / (t2 - t1)
    assert expected > 0.5
    assert abs(measured - expected) / expected < 0.01, (measured, expected)


def pull_by_velocity(identifier, speed, params=(), duration=12.0, window=3.0, h=0.005,
                     stiffness=2e5, damping=1e5, watch=()):
    """Drag D_hf along X at a prescribed `speed` through a spring-damper hitch
    (explicit coupling: each step the force from the current port state is
    held). Returns the mean pulling force over the last `window` seconds and
    the mean of each `watch` output over it."""
    with Slave(identifier, params) as s:
        x0, y0 = s.get("D_hf.x", "D_hf.y")
        forces, watched = [], []
        n = int(round(duration / h))
        for i in range(n):
            x, y, vx, vy = s.get("D_hf.x", "D_hf.y", "D_hf.vx", "D_hf.vy")
            fx = stiffness * (x0 + speed * s.time - x) + damping * (speed - vx)
            fy = stiffness * (y0 - y) - damping * vy
            s.set("D_hf.Fx", fx)
            s.set("D_hf.Fy", fy)
            s.step(h)
            if (n - i) * h <= window:
                forces.append(fx)
                watched.append([s.get(name) for name in watch] if watch else [])
        means = np.mean(np.array(watched), axis=0) if watch else []
        return float(np.mean(forces)), dict(zip(watch, means)), s.mass() * GRAVITY, s.start("ground.f")
