"""The seeder FMU (JD 1895 air drill) in fmpy: validation, statics,
pulling lifted and lowered (ASAE D497 draft), seed_demand. Each test says
what it compares and why the tolerance is what it is."""

from fmpy.validation import validate_fmu

from _towed import assert_force_accelerates_it, assert_settles_on_its_tires, fmu_archive, pull_by_velocity

MASS = 13_500.0


def d497(v, a=300.0, b=0.0, c=8.0, texture=1.0, rows=52):
    """ASAE D497 draft F (A + B v + C v^2) rows with the FMU's default parameters."""
    return texture * (a + b * v + c * v * v) * rows


def test_fmpy_validation_finds_no_problem():
    assert validate_fmu(fmu_archive("seeder")) == []


def test_at_rest_it_settles_on_its_wheels_with_deflection_load_over_stiffness():
    # lowered, but at rest the openers draw nothing
    assert_settles_on_its_tires("seeder", MASS, {"lowered": True})


def test_a_constant_force_at_the_hitch_accelerates_it_at_f_over_m():
    # lifted, 30 kN from rest: 1.23 m/s^2 expected (see _towed for the comparison)
    assert_force_accelerates_it("seeder", 30e3)


def test_dragged_lifted_the_pull_is_rolling_resistance():
    # Lifted at 2 m/s: pull = f m g; 0.2 % for the residual hitch oscillation.
    force, _, weight, f = pull_by_velocity("seeder", 2.0)
    assert abs(force - f * weight) / (f * weight) < 2e-3


def test_dragged_lowered_the_pull_is_rolling_resistance_plus_draft():
    # Lowered at 2 m/s: pull = f m g + D497 draft at 2 m/s (17.3 kN, more than
    # the rolling resistance); the draft output must be the formula. 0.2 % as
    # above; the draft output follows the speed, which is 2 m/s to ~1e-4.
    force, means, weight, f = pull_by_velocity(
        "seeder", 2.0, {"lowered": True}, watch=("draft", "speed", "seed_demand")
    )
    assert abs(means["speed"] - 2.0) < 1e-3
    assert abs(means["draft"] - d497(2.0)) / d497(2.0) < 1e-3
    expected = f * weight + d497(2.0)
    assert abs(force - expected) / expected < 2e-3
    # seed_demand = seeding rate x working width x speed:
    # 100 kg/ha = 0.01 kg/m^2, 13.2 m, 2 m/s -> 0.264 kg/s (same 1e-3 as the speed)
    assert abs(means["seed_demand"] - 0.01 * 13.2 * 2.0) / 0.264 < 1e-3


def test_seed_demand_is_zero_while_lifted():
    _, means, _, _ = pull_by_velocity("seeder", 2.0, duration=4.0, window=1.0, watch=("seed_demand", "draft"))
    assert means == {"seed_demand": 0.0, "draft": 0.0}
