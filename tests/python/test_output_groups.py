"""The elements' outputs read now and then against the same outputs read
after every step, in fmpy's FMU2Slave.

The FMUs write the outputs other than the hinge ports when a getter first
reads them after a step (docs/models.md, "Integrator"): a master that records
every tenth step pays for the body's, the wheels' and the element's own
outputs only then. What that must not change: the values are those of the
state the step left, whoever asks and whatever inputs were set since. So
each FMU is stepped twice with the same inputs changing at every step:
once reading every output right after each step, once reading them only at
every tenth step, after the next step's inputs are set. The values at the
common steps are compared bit for bit (no tolerance: the same arithmetic on
the same state gives the same bits; an output worked out from an input set
after the step, or from a later state, would differ)."""

import math
import shutil
import tempfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

H = 0.001  # the communication step, s (the master's)
STEPS = 1500  # 1.5 s
EVERY = 10  # the sparse reader reads every tenth step


def steer(k):
    return 0.15 * math.sin(2 * math.pi * k * H)


def pull(k):
    return 4000.0 + 1500.0 * math.sin(2 * math.pi * 2 * k * H)


# start values, and the inputs each step sets (name -> value of step k)
CASES = {
    "tractor": ({"v0": 2.0}, {"speed_ref": lambda k: 2.0 + 0.5 * k * H, "steer": steer}),
    "hopper": ({"v0": 2.0}, {"D_hf.Fx": pull, "D_hf.Fy": lambda k: 0.1 * pull(k), "seed_outflow": lambda k: 2.0}),
    "seeder": ({"v0": 2.0, "lowered": True}, {"D_hf.Fx": pull, "D_hf.Fy": lambda k: -0.1 * pull(k)}),
}


def run(path, start, inputs, read_at):
    """Step `path` STEPS times from `start`, setting `inputs` before each
    step; returns {k: every output after step k} for the steps `read_at`
    says, read right after step k (`after_set` False) or after the inputs of
    step k + 1 are set (True)."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    unzipped = extract(str(path), tempfile.mkdtemp())
    rows = {}
    try:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName="groups")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        for name, value in start.items():
            if isinstance(value, bool):
                fmu.setBoolean([vr[name]], [value])
            else:
                fmu.setReal([vr[name]], [value])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()

        def set_inputs(k):
            names = list(inputs)
            fmu.setReal([vr[n] for n in names], [inputs[n](k) for n in names])

        set_inputs(0)
        for k in range(STEPS):
            fmu.doStep(k * H, H)
            read, after_set = read_at(k)
            if read and not after_set:
                rows[k] = fmu.getReal(outputs)
            set_inputs(k + 1)
            if read and after_set:
                rows[k] = fmu.getReal(outputs)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
    return rows, [v.name for v in md.modelVariables if v.causality == "output"]


@pytest.mark.parametrize("name", list(CASES))
def test_outputs_read_now_and_then_are_those_read_after_every_step(fmu_path, name):
    start, inputs = CASES[name]
    path = fmu_path(name)
    every, names = run(path, start, inputs, lambda k: (True, False))
    sparse, _ = run(path, start, inputs, lambda k: ((k + 1) % EVERY == 0, True))
    assert len(sparse) == STEPS // EVERY
    moved = set()
    for k, row in sparse.items():
        for n, a, b in zip(names, every[k], row):
            assert a == b or (math.isnan(a) and math.isnan(b)), f"{name}.{n} after step {k}: {a!r} read at once, {b!r} later"
            if a != every[0][names.index(n)]:
                moved.add(n)
    # the comparison is not of constants: the body, the wheels and the
    # element's own outputs moved during the run
    print(f"\n[{name}] {len(names)} outputs, {len(moved)} of them moved, {len(sparse)} rows compared")
    for must in ("x", "yaw", "wheel[1].Fz", "wheel[4].omega"):
        assert must in moved, f"{name}.{must} did not move"
    own = {"tractor": "drive_force", "hopper": "product_mass", "seeder": "draft"}[name]
    assert own in moved, f"{name}.{own} did not move"
