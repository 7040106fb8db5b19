"""The hopper FMU (JD 1910 air cart) in fmpy: validation, statics, pulling,
product mass, carried. Each test says what it compares and why the
tolerance is what it is."""

from fmpy.validation import validate_fmu

from _towed import (
    GRAVITY,
    Slave,
    assert_force_accelerates_it,
    assert_settles_on_its_tires,
    fmu_archive,
    pull_by_velocity,
)

EMPTY, FULL = 4876.0, 18738.0  # docs/machines.md: 1910 430 bu, empty / full grain + fertiliser


def test_fmpy_validation_finds_no_problem():
    assert validate_fmu(fmu_archive("hopper")) == []


def test_at_rest_it_settles_on_its_tires_with_deflection_load_over_stiffness():
    # full cart: the tires carry cart + product
    assert_settles_on_its_tires("hopper", FULL)


def test_a_constant_force_at_the_tongue_accelerates_it_at_f_over_m():
    # 40 kN from rest: 1.14 m/s^2 expected (see _towed for the comparison)
    assert_force_accelerates_it("hopper", 40e3)


def test_dragged_at_constant_speed_the_pull_is_rolling_resistance():
    # Steady towing at 2 m/s on free-rolling wheels: no traction, the tires
    # carry m g, so the pull is f m g (f = 0.10). Averaged over the last 3 s
    # of 12 s (the hitch mode, k = 200 kN/m, c = 100 kN s/m, is damped at zeta ~ 0.8); 0.5 %
    # covers what is left of it.
    force, _, weight, f = pull_by_velocity("hopper", 2.0)
    assert abs(force - f * weight) / (f * weight) < 2e-3


def test_product_falls_by_the_integral_of_seed_outflow():
    # 10 kg/s for 20 s, then 2.5 kg/s for 8 s: 220 kg leave. The FMU removes
    # outflow x step each step, so the balance is exact up to rounding (1e-9).
    with Slave("hopper", {"seed_outflow": 10.0}) as s:
        m0 = s.get("product_mass")
        assert m0 == FULL - EMPTY
        s.run(20.0, 0.01)
        s.set("seed_outflow", 2.5)
        s.run(8.0, 0.01)
        assert abs(s.get("product_mass") - (m0 - 220.0)) < 1e-9 * m0
        assert abs(s.get("total_mass") - (FULL - 220.0)) < 1e-9 * FULL


def test_running_empty_clamps_at_zero_and_is_logged_once(capsys):
    # 50 kg asked for at 20 kg/s: empty after 2.5 s; product stays exactly 0
    # and the FMU says so once through the FMI logger (category logEvents).
    with Slave("hopper", {"product_mass0": 50.0, "seed_outflow": 20.0}, logging=True) as s:
        s.run(5.0, 0.01)
        assert s.get("product_mass") == 0.0
        assert s.get("total_mass") == EMPTY
    out = capsys.readouterr().out
    assert out.count("the hopper is empty") == 1, out


def test_carried_it_has_no_tire_forces():
    # carried: no ground contact; the centre of mass starts at h_cg and,
    # with nothing holding it here, falls freely: z = h_cg - g t^2 / 2.
    with Slave("hopper", {"carried": True, "h_cg": 2.5}) as s:
        assert s.get("z") == 2.5
        s.run(0.4, 0.01)
        for i in range(1, 5):
            assert s.get(f"wheel[{i}].Fz", f"wheel[{i}].Fx", f"wheel[{i}].Fy") == [0.0, 0.0, 0.0]
        assert abs(s.get("z") - (2.5 - 0.5 * GRAVITY * 0.4**2)) < 1e-9
