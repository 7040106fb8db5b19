"""seed001.fmu (seed 001's linear model) in fmpy: validation, and its
simulated heading response against a model built here independently.

The independent model: the unit's exact plane kinematics (positions of the
centres of mass and joints as functions of y1, beta1...beta4), its forces
as the paper states them (every member's rolling and working resistance
along its own axis, the tractor's thrust balancing them, the steered
wheels' rolling resistance along the wheels), generalised forces
Q = sum F . dr/dq, and the linearisation K = -dQ/dq, b = dQ/dalpha taken
by finite differences at the aligned unit. The FMU computes its
coefficients in closed form (the paper's A_ij); the two share nothing but
the parameter values, read from the modelDescription.
"""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import fmu_file, start_values

G = 9.81
# whole input periods fitted
PERIODS = 4


def test_validate_fmu_finds_no_problem():
    assert validate_fmu(str(fmu_file("seed001"))) == []


def test_model_description_names_the_papers_symbols():
    md = read_model_description(str(fmu_file("seed001")))
    names = {v.name: v for v in md.modelVariables}
    for p in ["f", "m1", "J1", "a1", "l1", "G1f", "m2", "J2", "a2", "l2", "m3", "a3", "l3", "m4", "J4", "a4", "R2", "R4"]:
        assert names[p].causality == "parameter", p
    assert names["steer"].causality == "input"
    assert names["yaw"].causality == "output"
    assert names["yaw"].unit == "rad"


def e(angle):
    return np.array([math.cos(angle), math.sin(angle)])


def positions(p, q):
    """Centres of mass C1..C4 and the front axle point of the aligned unit
    displaced by q = (y1, b1, b2, b3, b4) (x1 = 0)."""
    y1, b1, b2, b3, b4 = q
    c1 = np.array([0.0, y1])
    o2 = c1 - (p["l1"] - p["a1"]) * e(b1)
    c2 = o2 - p["a2"] * e(b2)
    o3 = o2 - p["l2"] * e(b2)
    c3 = o3 - p["a3"] * e(b3)
    o4 = o3 - p["l3"] * e(b3)
    c4 = o4 - p["a4"] * e(b4)
    front = c1 + p["a1"] * e(b1)
    return c1, c2, c3, c4, front


def forces(p, q, alpha):
    """(point index, force) pairs: resistances along the members, the
    tractor's thrust and rear rolling resistance along it, the steered
    wheels' rolling resistance along them at the front axle."""
    f = p["f"]
    s2 = f * p["m2"] * G + p["R2"]
    s3 = f * p["m3"] * G
    s4 = f * p["m4"] * G + p["R4"]
    front = f * p["G1f"]
    rear = f * (p["m1"] * G - p["G1f"])
    thrust = rear + front + s2 + s3 + s4
    _, b1, b2, b3, b4 = q
    return [
        (0, (thrust - rear) * e(b1)),
        (4, -front * e(b1 + alpha)),
        (1, -s2 * e(b2)),
        (2, -s3 * e(b3)),
        (3, -s4 * e(b4)),
    ]


def generalised_forces(p, q, alpha, eps=1e-4):
    """Q_k = sum F . dr/dq_k, dr/dq by central differences of the positions."""
    q = np.asarray(q, float)
    Q = np.zeros(5)
    for k in range(5):
        dq = np.zeros(5)
        dq[k] = eps
        plus, minus = positions(p, q + dq), positions(p, q - dq)
        for i, force in forces(p, q, alpha):
            Q[k] += force @ ((plus[i] - minus[i]) / (2 * eps))
    return Q


def independent_model(p):
    """M from the kinetic energy, K = -dQ/dq, b = dQ/dalpha (central differences)."""
    d1 = p["l1"] - p["a1"]
    rows = [
        (p["m1"], [1, 0, 0, 0, 0]),
        (p["m2"], [1, -d1, -p["a2"], 0, 0]),
        (p["m3"], [1, -d1, -p["l2"], -p["a3"], 0]),
        (p["m4"], [1, -d1, -p["l2"], -p["l3"], -p["a4"]]),
    ]
    M = np.diag([0.0, p["J1"], p["J2"], p["J3"], p["J4"]])
    for m, g in rows:
        g = np.array(g, float)
        M += m * np.outer(g, g)
    h = 1e-4
    K = np.zeros((5, 5))
    for k in range(5):
        dq = np.zeros(5)
        dq[k] = h
        K[:, k] = -(generalised_forces(p, dq, 0.0) - generalised_forces(p, -dq, 0.0)) / (2 * h)
    b = (generalised_forces(p, np.zeros(5), h) - generalised_forces(p, np.zeros(5), -h)) / (2 * h)
    keep = [0, 1, 2, 4] if p["m3"] == 0 and p["J3"] == 0 and p["l3"] == 0 else list(range(5))
    return M[np.ix_(keep, keep)], K[np.ix_(keep, keep)], b[keep]


def heading_gain(p, w, at_axle):
    M, K, b = independent_model(p)
    if not at_axle:
        # the paper: F'rf1 alpha in the y1 equation only (its eq. 16-17)
        b = np.zeros_like(b)
        b[0] = p["f"] * p["G1f"]
    return np.linalg.solve(K - w * w * M, b)[1]


def simulated_gain(w, start):
    """beta1 / alpha of the FMU in fmpy, alpha = A sin(w t) from rest, fitted
    (sin, cos, offset, drift) over the last PERIODS periods."""
    h = 0.01
    period = 2 * math.pi / w
    stop = round((max(30.0, period) + PERIODS * period) / h) * h
    t = np.arange(0.0, stop + h / 2, h)
    amplitude = 0.01
    signal = np.array(
        list(zip(t, amplitude * np.sin(w * t))), dtype=[("time", float), ("steer", float)]
    )
    r = simulate_fmu(
        str(fmu_file("seed001")),
        fmi_type="CoSimulation",
        stop_time=stop,
        step_size=h,
        output_interval=h,
        start_values=start,
        input=signal,
        output=["yaw", "steer"],
    )
    window = r["time"] >= r["time"][-1] - PERIODS * period - 1e-9
    tt = r["time"][window]
    basis = np.column_stack([np.sin(w * tt), np.cos(w * tt), np.ones_like(tt), tt - tt.mean()])
    cy = np.linalg.lstsq(basis, r["yaw"][window], rcond=None)[0]
    cu = np.linalg.lstsq(basis, r["steer"][window], rcond=None)[0]
    gain = math.hypot(cy[0], cy[1]) / math.hypot(cu[0], cu[1])
    phase = math.atan2(cy[1], cy[0]) - math.atan2(cu[1], cu[0])
    return gain * math.copysign(1.0, math.cos(phase))


@pytest.mark.parametrize(
    "w, start",
    [
        (0.2, {}),
        (0.2, {"f": 0.16}),
        (0.3, {"steer_at_axle": True}),
        (0.25, {"m3": 300.0, "J3": 80.0, "a3": 0.6, "l3": 1.2, "l2": 4.15}),
    ],
)
def test_heading_response_equals_the_independent_model(w, start):
    """The FMU's simulated beta1/alpha (sign included) against the
    independent linearisation. Tolerance 2e-3: the fit over four periods
    keeps up to ~6e-4 of the undamped modes' free oscillation (measured),
    and fmpy
    interpolates the input linearly between the 10 ms samples, which the
    FMU holds over each step (a delay of h/2: 0.1 deg, 2e-6 in the
    amplitude); the finite differences err by ~1e-9."""
    p = {k: v for k, v in start_values(fmu_file("seed001")).items() if isinstance(v, float)}
    p.update({k: float(v) for k, v in start.items() if not isinstance(v, bool)})
    expected = heading_gain(p, w, start.get("steer_at_axle", False))
    got = simulated_gain(w, start)
    print(f"w {w} {start}: simulated {got:.6f}, independent model {expected:.6f}")
    assert got == pytest.approx(expected, rel=2e-3)
