"""tractor.fmu in fmpy: validation, co-simulation, and analytic checks.

Every check compares the FMU's outputs with something the FMU does not
compute itself: fmpy's validator, the statics of a rigid body on springs,
the gear ratio of the drivetrain, the kinematics of a steered vehicle. Each
docstring says what is compared against what, and why the tolerance.

Measured values are printed (run pytest with -s to see them).
"""

import math
import shutil
import tempfile
from ctypes import byref

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

G = 9.81
STEP = 0.01  # communication step, s (the FMU integrates internally with RK4 at max_step = 1 ms)
WHEELS = (1, 2, 3, 4)  # front left, front right, rear left, rear right


def wheel(i, what):
    return f"wheel[{i}].{what}"


WHEEL_OUTPUTS = [wheel(i, k) for i in WHEELS for k in ("omega", "deflection", "r_dyn", "Fx", "Fy", "Fz", "slip")]


def simulate(path, stop, inputs, outputs=None):
    """Co-simulate `path` for `stop` seconds with constant start values/inputs."""
    return simulate_fmu(
        str(path),
        fmi_type="CoSimulation",
        start_time=0.0,
        stop_time=stop,
        step_size=STEP,
        output_interval=STEP,
        start_values=inputs,
        output=outputs,
    )


def report(name, **numbers):
    text = ", ".join(f"{k} = {v:.6g}" for k, v in numbers.items())
    print(f"\n[{name}] {text}")


# ---------------------------------------------------------------------------


def test_validate_fmu_finds_no_problem(tractor_fmu):
    """fmpy's validator (schema, variable attributes, units, structure) against
    the FMI 2.0 rules: an independent implementation of the standard. No
    tolerance: the list of problems must be empty."""
    problems = validate_fmu(str(tractor_fmu))
    assert problems == [], "\n".join(problems)
    md = read_model_description(str(tractor_fmu))
    assert md.fmiVersion == "2.0"
    assert md.coSimulation is not None and md.modelExchange is None
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def test_cosimulation_runs_30_s(tractor_fmu):
    """fmpy's own co-simulation master runs the FMU for 30 s (the default
    experiment) at a 10 ms step; every output stays finite and the time grid
    is the one fmpy asked for (no step was rejected)."""
    result = simulate(tractor_fmu, 30.0, {"speed_ref": 2.8})
    t = result["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(30.0, abs=1e-9)
    assert len(t) == round(30.0 / STEP) + 1
    for name in result.dtype.names:
        assert np.all(np.isfinite(result[name])), name
    assert result["x"][-1] > 50.0, "the tractor moved forward"


def test_governor_reaches_and_holds_2_8_m_s_from_rest(tractor_fmu):
    """From rest, speed_ref = 2.8 m/s (10 km/h, seed 000): the PI governor
    must bring the forward speed to the set point and hold it. Truth: the set
    point itself. Tolerance: |speed - 2.8| < 0.01 m/s over the last 10 s of a
    30 s run (0.36 %: far below what a speed sensor of a tractor resolves,
    and far above the integrator's error). Overshoot and the 1 % settling
    time are reported; overshoot must stay below 10 % (a governor that
    overshoots more would be tuned wrongly, not merely imprecise)."""
    ref = 2.8
    result = simulate(tractor_fmu, 30.0, {"speed_ref": ref}, ["speed", "drive_force", "drive_power"])
    t, v = result["time"], result["speed"]
    assert v[0] == pytest.approx(0.0, abs=1e-9), "starts at rest"
    late = t >= 20.0
    deviation = np.max(np.abs(v[late] - ref))
    overshoot = max(0.0, v.max() - ref)
    outside = np.nonzero(np.abs(v - ref) > 0.01 * ref)[0]
    settling = t[outside[-1] + 1] if len(outside) else 0.0
    rise = t[np.argmax(v >= 0.9 * ref)]
    report(
        "governor",
        overshoot_m_s=overshoot,
        overshoot_pct=100 * overshoot / ref,
        rise_time_90pct_s=rise,
        settling_time_1pct_s=settling,
        max_dev_last_10s=deviation,
        peak_drive_power_kW=result["drive_power"].max() / 1e3,
    )
    assert deviation < 0.01
    assert overshoot < 0.10 * ref
    assert settling < 20.0


def test_static_tire_deflection_is_load_over_stiffness(tractor_fmu, tractor_start):
    """At rest on flat ground, each wheel's deflection must equal its normal
    load over the radial stiffness from the modelDescription start values
    (tire_f.stiffness, tire_r.stiffness). At rest the deflection rate is zero,
    so the damping term of the radial spring-damper vanishes and
    Fz = k * deflection holds exactly: tolerance 1e-6 relative (the residual
    motion after 10 s, well below a micrometre).

    The loads themselves are checked against statics of the rigid body:
    the front axle carries m g l_r / L, the rear m g l_f / L, half per wheel
    (docs/models.md, analytic checks, 'Statics'). Tolerance 0.1 %: the body pitches slightly
    under the unequal deflections, which moves the hubs (below the centre of
    mass) horizontally and shifts the lever arms by well under 0.05 %."""
    p = tractor_start
    result = simulate(tractor_fmu, 10.0, {"speed_ref": 0.0}, WHEEL_OUTPUTS + ["vz", "speed"])
    last = -1
    assert abs(result["vz"][last]) < 1e-6 and abs(result["speed"][last]) < 1e-6, "at rest"
    m = p["mass"]
    l_f, l_r = p["axle_f.x"], -p["axle_r.x"]
    L = l_f + l_r
    expected_load = {1: m * G * l_r / L / 2, 3: m * G * l_f / L / 2}
    expected_load[2], expected_load[4] = expected_load[1], expected_load[3]
    worst_hooke = worst_statics = 0.0
    for i in WHEELS:
        k = p["tire_f.stiffness"] if i <= 2 else p["tire_r.stiffness"]
        fz = result[wheel(i, "Fz")][last]
        deflection = result[wheel(i, "deflection")][last]
        hooke = abs(deflection / (fz / k) - 1)
        statics = abs(deflection / (expected_load[i] / k) - 1)
        report(
            f"deflection wheel {i}",
            deflection_mm=1e3 * deflection,
            Fz_over_k_mm=1e3 * fz / k,
            statics_mm=1e3 * expected_load[i] / k,
            rel_err_hooke=hooke,
            rel_err_statics=statics,
        )
        worst_hooke, worst_statics = max(worst_hooke, hooke), max(worst_statics, statics)
    assert worst_hooke < 1e-6
    assert worst_statics < 1e-3
    total = sum(result[wheel(i, "Fz")][last] for i in WHEELS)
    assert total == pytest.approx(m * G, rel=1e-6), "the tires carry the weight"


def test_wheel_speeds_on_a_straight_run(tractor_fmu, tractor_start):
    """Straight run at 2.8 m/s, steady state (t = 30 s).

    1. omega * r_dyn * (1 - slip) == speed on every wheel: with no yaw the
       wheel centres move at the body's forward speed, and the traction slip
       is defined as 1 - v/(omega r_dyn). Tolerance 1e-6 relative (rounding
       and the residual pitch/heave velocity at steady state).
    2. front and rear differ: the MFWD gears the front axle to the rear one
       with omega_f / omega_r = (R0_rear / R0_front)(1 + mfwd_lead), read from
       the start values. With no turn the differentials do not move, so the
       ratio is exact: tolerance 1e-9. The front tires (smaller, with lead)
       then turn visibly faster and slip more than the rear ones.
    3. left and right agree on a straight run: tolerance 1e-9 relative."""
    p = tractor_start
    result = simulate(tractor_fmu, 30.0, {"speed_ref": 2.8}, WHEEL_OUTPUTS + ["speed", "yaw_rate"])
    last = -1
    v = result["speed"][last]
    assert abs(result["yaw_rate"][last]) < 1e-9
    for i in WHEELS:
        omega = result[wheel(i, "omega")][last]
        r_dyn = result[wheel(i, "r_dyn")][last]
        slip = result[wheel(i, "slip")][last]
        report(f"wheel {i}", omega=omega, r_dyn=r_dyn, slip=slip, omega_r_dyn=omega * r_dyn, speed=v)
        assert omega * r_dyn * (1 - slip) == pytest.approx(v, rel=1e-6)
    omega = {i: result[wheel(i, "omega")][last] for i in WHEELS}
    ratio = p["tire_r.radius"] / p["tire_f.radius"] * (1 + p["mfwd_lead"])
    report("MFWD", omega_ratio=omega[1] / omega[3], gear_ratio=ratio)
    assert omega[1] / omega[3] == pytest.approx(ratio, rel=1e-9)
    assert omega[1] > 1.2 * omega[3], "front and rear differ"
    assert result[wheel(1, "slip")][last] > result[wheel(3, "slip")][last], "the front axle leads"
    for left, right in ((1, 2), (3, 4)):
        for what in ("omega", "r_dyn", "slip", "Fz", "deflection"):
            a, b = result[wheel(left, what)][last], result[wheel(right, what)][last]
            assert a == pytest.approx(b, rel=1e-9, abs=1e-12), f"{what} {left} vs {right}"


def circle_fit(x, y):
    """Least-squares circle through points: centre and radius."""
    a = np.c_[2 * x, 2 * y, np.ones_like(x)]
    (cx, cy, c), *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    return cx, cy, math.sqrt(c + cx**2 + cy**2)


@pytest.mark.parametrize(
    "case",
    [
        {},  # the defaults: mfwd_lead 0.03, ground.f 0.10
        {"mfwd_lead": 0.0, "ground.f": 0.0},
    ],
    ids=["defaults", "no-lead-no-rolling-resistance"],
)
def test_steady_turn_matches_the_kinematic_yaw_rate(tractor_fmu, tractor_start, case):
    """Steady turn at 1 m/s with steer = 0.1 rad, steady state over 30...60 s.

    Truth 1, kinematics (docs/models.md): yaw rate r = v tan(steer) / L and the
    rear-axle centre on a circle of radius R = L / tan(steer), with
    L = axle_f.x - axle_r.x and v the forward speed (equal at the centre of
    mass and the rear-axle centre, both on the body's x axis). R is fitted to
    the rear-axle centre's path, independent of the yaw-rate output.
    Tolerance 2 %. Kinematics ignores tire slip angles. At this lateral
    acceleration (0.03 m/s^2) the understeer term K v^2 of the bicycle model is
    below 0.1 %. Longitudinal forces on the steered front wheels matter more:
    the MFWD lead pushes them, the rigid front-rear coupling brakes them in a
    turn (the front axle runs on a larger radius), rolling resistance brakes
    them. Tilted by the steer angle, such a force X_f changes the front
    lateral force, and the yaw rate by X_f / C_f (C_f = front cornering
    stiffness), 0.5...1.2 % here.

    Truth 2, the steady-state bicycle model with that term:
    r = (v tan(steer) / L) (1 + X_f / C_f) / (1 + K v^2),
    K = m (l_r / C_f - l_f / C_r) / L^2, C = tire_*.cornering x axle load,
    X_f the front wheels' longitudinal forces (FMU outputs). Tolerance 0.5 %
    for what this small-angle model leaves out (Ackermann and track, load
    transfer, where rolling resistance acts)."""
    p = tractor_start
    steer, speed = 0.1, 1.0
    inputs = {"speed_ref": speed, "steer": steer, **case}
    outputs = ["x", "y", "yaw", "yaw_rate", "speed"] + WHEEL_OUTPUTS
    result = simulate(tractor_fmu, 60.0, inputs, outputs)
    t = result["time"]
    window = t >= 30.0
    l_f, l_r = p["axle_f.x"], -p["axle_r.x"]
    L = l_f + l_r
    v = result["speed"][window]
    r = result["yaw_rate"][window]
    assert np.ptp(r) < 1e-4 * abs(r.mean()), "steady state"
    r_kin = v * math.tan(steer) / L
    err_kin = np.max(np.abs(r / r_kin - 1))

    yaw = result["yaw"][window]
    xr = result["x"][window] - l_r * np.cos(yaw)
    yr = result["y"][window] - l_r * np.sin(yaw)
    _, _, radius = circle_fit(xr, yr)
    radius_kin = L / math.tan(steer)
    err_radius = abs(radius / radius_kin - 1)

    last = -1
    fz = {i: result[wheel(i, "Fz")][last] for i in WHEELS}
    x_f = result[wheel(1, "Fx")][last] + result[wheel(2, "Fx")][last]
    c_f = p["tire_f.cornering"] * (fz[1] + fz[2])
    c_r = p["tire_r.cornering"] * (fz[3] + fz[4])
    m = p["mass"]
    K = m * (l_r / c_f - l_f / c_r) / L**2
    v_last = result["speed"][last]
    r_bicycle = v_last * math.tan(steer) / L * (1 + x_f / c_f) / (1 + K * v_last**2)
    err_bicycle = abs(result["yaw_rate"][last] / r_bicycle - 1)
    report(
        f"turn {case}",
        yaw_rate=r.mean(),
        kinematic=r_kin.mean(),
        rel_err_kinematic=float(np.mean(r / r_kin - 1)),
        rear_radius_m=radius,
        kinematic_radius_m=radius_kin,
        rel_err_radius=radius / radius_kin - 1,
        X_f_N=x_f,
        X_f_over_C_f=x_f / c_f,
        K_v2=K * v_last**2,
        bicycle=r_bicycle,
        rel_err_bicycle=result["yaw_rate"][last] / r_bicycle - 1,
    )
    assert err_kin < 0.02
    assert err_radius < 0.02
    assert err_bicycle < 0.005
    # the rear-axle path and the yaw rate tell the same story
    assert radius == pytest.approx(v.mean() / r.mean(), rel=1e-3)


# ---------------------------------------------------------------------------
# The logger, through fmpy's own FMU2Slave


def test_logger_names_the_variable_of_a_bad_parameter(tractor_fmu):
    """fmpy's FMU2Slave with our own logger callback (through fmpy's proxy,
    which formats the variadic message): setting mass = -1000 kg must return
    fmi2Error, and the logged message must name 'mass'. The instance must
    still be freed cleanly afterwards, and a fresh instance must work."""
    md = read_model_description(str(tractor_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []

    def logger(env, instance, status, category, message):
        messages.append((status, instance.decode(), category.decode(), message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))

    unzipped = extract(str(tractor_fmu), tempfile.mkdtemp())
    try:
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipped,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="tractor1",
        )
        fmu.instantiate(callbacks=callbacks, loggingOn=False)
        with pytest.raises(FMICallException) as err:
            fmu.setReal([vr["mass"]], [-1000.0])
        assert err.value.status == 3, "fmi2Error"
        errors = [m for m in messages if m[0] == 3]
        assert errors, messages
        status, instance, category, text = errors[-1]
        print(f"\n[logger] {category}: {text}")
        assert instance == "tractor1"
        assert category == "logStatusError"
        assert "mass" in text and "-1000" in text
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, 0.01)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unzipped, ignore_errors=True)
