"""ABI abuse of the FMUs' shared libraries (tractor.fmu and seed001.fmu, the
paper model: an element and a model that shares only the export layer with
it), from C-level ctypes calls.

Each case runs in a SUBPROCESS (abi_child.py), so a crash of the library (a
segfault, an abort from a panic crossing the ABI) shows up as a failed test
with the signal, instead of killing pytest. The child must exit normally
and report the statuses of its calls; the assertions are made here.

Truth: the FMI 2.0 standard's state machine and status codes (section 2.1.3
and 4.2.4): calls out of order or with bad values return fmi2Error (3) or
fmi2Discard (2) with a message through the logger, never a crash.
"""

import json
import pathlib
import subprocess
import sys

import pytest
from fmpy import read_model_description

from conftest import fmu_binary, fmu_file

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
CHILD = pathlib.Path(__file__).with_name("abi_child.py")


# The variables each FMU offers for the roles the cases abuse (abi_child.py).
ROLES = {
    "tractor": {
        "output": "speed",
        "input": "steer",
        "input2": "speed_ref",
        "force": "D_hr.Fx",
        "param": "mass",
        "init_param": "tire_f.stiffness",
        "trace": ["speed", "x", "yaw_rate", "wheel[1].omega", "wheel[3].Fz"],
        "diverge": "D_hr.Fx",
    },
    "seed001": {
        "output": "yaw",
        "input": "steer",
        "input2": "F_delta1f",
        "force": "F_delta1",
        "param": "m1",
        "init_param": "J1",
        "trace": ["yaw", "y1", "yaw_rate", "beta2", "beta4"],
    },
}


@pytest.fixture(scope="module", params=sorted(ROLES))
def fmu(request):
    return request.param


@pytest.fixture(scope="module")
def roles(fmu):
    return ROLES[fmu]


@pytest.fixture(scope="module")
def run_case(fmu, tmp_path_factory):
    path = fmu_file(fmu)
    md = read_model_description(str(path))
    meta = {
        "guid": md.guid,
        "vr": {v.name: v.valueReference for v in md.modelVariables},
        "roles": ROLES[fmu],
    }
    binary = fmu_binary(fmu, tmp_path_factory)

    def run(case):
        proc = subprocess.run(
            [sys.executable, str(CHILD), str(binary), json.dumps(meta), case],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert proc.returncode == 0, (
            f"child for case {case!r} did not exit normally (return code {proc.returncode}; "
            f"a negative code is the signal that killed it)\nstdout:\n{proc.stdout[-3000:]}\n"
            f"stderr:\n{proc.stderr[-3000:]}"
        )
        lines = proc.stdout.strip().splitlines()
        assert lines, f"no output from case {case!r}; stderr:\n{proc.stderr}"
        return json.loads(lines[-1])

    run.fmu = fmu
    return run


def messages_of(entry):
    return " | ".join(entry["messages"])


def test_version_and_platform(run_case):
    out = run_case("info")
    assert out == {**out, "version": "2.0", "platform": "default"}


def test_null_instance_on_every_function(run_case):
    """Every function taking an fmi2Component returns fmi2Error for NULL
    (fmi2FreeInstance(NULL) simply returns)."""
    out = run_case("null_instance")
    statuses = {k: v for k, v in out.items() if not k.startswith("_")}
    assert len(statuses) == 30
    bad = {k: v for k, v in statuses.items() if v != ERROR}
    assert not bad, bad


def test_instantiate_refuses_bad_arguments(run_case):
    """GUID mismatch, a model-exchange request, a bad fmuType, no or empty
    instance name: NULL instance and an error message. No callbacks at all:
    NULL, and nothing to crash on. The message is always passed as an
    argument of a "%s" format, never as the format."""
    out = run_case("instantiate")
    assert not out["good"]["null"]
    for case, needle in [
        ("wrong_guid", "GUID"),
        ("null_guid", "GUID"),
        ("model_exchange", "co-simulation"),
        ("bad_type", "fmuType 7"),
        ("null_name", "instanceName"),
        ("empty_name", "instanceName"),
    ]:
        assert out[case]["null"], case
        assert needle in messages_of(out[case]), (case, out[case])
    assert out["null_callbacks"]["null"]
    assert out["formats"] == ["%s"]


@pytest.mark.parametrize(
    "sequence, expected, needle",
    [
        ("step_before_init", [ERROR], "fmi2DoStep is not allowed in state Instantiated"),
        ("exit_before_enter", [ERROR], "fmi2ExitInitializationMode is not allowed"),
        ("terminate_before_init", [ERROR], "fmi2Terminate is not allowed"),
        ("enter_twice", [OK, ERROR], "fmi2EnterInitializationMode is not allowed"),
        ("setup_after_init", [OK, OK, OK, ERROR], "fmi2SetupExperiment is not allowed"),
        ("step_in_init_mode", [OK, ERROR], "InitializationMode"),
        ("get_before_init", [ERROR], "fmi2GetReal is not allowed in state Instantiated"),
        ("step_after_terminate", [OK, OK, OK, OK, OK, ERROR], "Terminated"),
        ("terminate_twice", [OK, OK, OK, OK, ERROR], "fmi2Terminate is not allowed"),
        ("cancel_step", [OK, OK, OK, ERROR], "nothing to cancel"),
        ("fixed_param_after_init", [OK, OK, OK, ERROR], "{param}"),
        ("set_output", [OK, OK, OK, ERROR], "{output} (output"),
        ("reset_then_again", [OK, OK, OK, OK, OK, OK, OK, OK, OK], None),
    ],
)
def test_calls_out_of_order(run_case, roles, sequence, expected, needle):
    """Calls in an order the FMI 2.0 state machine forbids return fmi2Error
    with a message naming the call (or the variable); fmi2Reset recovers."""
    out = _cached(run_case, "out_of_order")[sequence]
    assert out["statuses"] == expected, out
    if needle:
        assert needle.format(**roles) in messages_of(out), out
    else:
        assert out["messages"] == [], out


@pytest.mark.parametrize(
    "case, expected, needle",
    [
        ("step_zero", [OK, OK, OK, ERROR], "communicationStepSize = 0"),
        ("step_negative", [OK, OK, OK, ERROR], "communicationStepSize = -0.01"),
        ("step_nan", [OK, OK, OK, ERROR], "communicationStepSize = NaN"),
        ("comm_point_mismatch", [OK, OK, OK, OK, ERROR], "does not match the FMU's time"),
        ("past_stop_time", [OK, OK, OK, OK, OK, ERROR], "past stopTime"),
        ("nan_steer", [OK, OK, OK, ERROR], "steer = NaN"),
        ("inf_speed_ref", [OK, OK, OK, ERROR], "{input2} = inf"),
        ("nan_hinge_force", [OK, OK, OK, ERROR], "{force} = NaN"),
        ("steer_out_of_range", [OK, OK, OK, ERROR], "steer = 3 is above its maximum 0.7"),
        ("negative_mass", [ERROR], "{param} = -16000 is below its minimum 1"),
        ("negative_stiffness_in_init", [OK, OK, ERROR], "{init_param}"),
        ("unknown_vr", [OK, OK, OK, ERROR], "unknown value reference 123456"),
        ("boolean_of_a_real", [OK, OK, OK, ERROR], "{output} (value reference"),
        ("integer_of_a_real", [OK, OK, OK, ERROR], "is Real, not Integer"),
        ("null_vr_array", [OK, OK, OK, ERROR], "null pointer"),
        ("null_value_array", [OK, OK, OK, ERROR], "null pointer"),
        ("zero_length_null_arrays", [OK, OK, OK, OK, OK], None),
        ("unknown_log_category", [ERROR], "logNope"),
        ("known_log_categories", [OK], None),
        ("stop_before_start", [ERROR], "stopTime"),
        ("diverging_hinge_force", [OK, OK, OK, OK, ERROR, OK], "diverged"),
    ],
)
def test_bad_values(run_case, roles, case, expected, needle):
    """Bad values (non-positive or NaN step, mismatching communication point,
    a step past stopTime, NaN/inf inputs, out-of-range parameters, unknown
    value references, wrong types, null arrays, a hinge force that makes the
    body diverge) return fmi2Error and a message naming the variable or the
    argument; the getters still answer afterwards. (A linear model cannot
    diverge in one step: that case is the tractor's only.)"""
    outcomes = _cached(run_case, "bad_values")
    if case == "diverging_hinge_force" and "diverge" not in roles:
        assert case not in outcomes
        return
    out = outcomes[case]
    assert out["statuses"] == expected, out
    if needle:
        assert needle.format(**roles) in messages_of(out), out
    else:
        assert out["messages"] == [], out


def test_error_state(run_case):
    """In the error state fmi2DoStep, fmi2SetReal, fmi2EnterInitializationMode
    and fmi2Terminate are refused; getters, fmi2GetFMUstate (allowed in the
    error state by the standard's table), fmi2SetFMUstate (which recovers),
    fmi2Reset and fmi2FreeFMUstate work."""
    out = run_case("error_state")
    assert out["init"] == [OK, OK, OK] and out["before"] == [OK, OK]
    assert out["into"] == ERROR
    assert set(out["refused"].values()) == {ERROR}, out["refused"]
    allowed = dict(out["allowed"])
    assert allowed.pop("init_after_reset") == [OK, OK, OK]
    assert set(allowed.values()) == {OK}, out["allowed"]


def test_fmu_state_round_trip(run_case):
    """fmi2GetFMUstate / SetFMUstate / serialize / deserialize: stepping on
    after a restore reproduces the same outputs bit for bit, in the same
    instance and in another instance from the serialized bytes; garbage and
    truncated bytes are an error and make no state."""
    out = run_case("fmu_state")
    assert out["statuses"] == [OK] * 6
    assert out["size"] > 0
    assert out["same_after_restore"]
    assert out["same_in_other_instance"]
    assert out["garbage"] == ERROR and out["garbage_state_null"]
    assert out["truncated"] == ERROR
    assert out["too_small"] == ERROR
    assert out["freed"] == [OK, True]


def test_parallel_instances_match_serial(run_case):
    """Four instances stepped on parallel threads give bit-identical
    outputs to the same four run one after the other: no shared mutable
    state in the library."""
    out = run_case("threads")
    assert out["lengths"] == [1500] * 4, out["lengths"]
    assert all(out["identical"]), out["identical"]
    assert out["distinct"]


_results = {}


def _cached(run_case, case):
    """Run a multi-sequence case once per FMU and share its outcome."""
    key = (run_case.fmu, case)
    if key not in _results:
        _results[key] = run_case(case)
    return _results[key]
