"""Child process of test_abi_abuse.py: abuses an FMU's shared library via ctypes.

    python abi_child.py <library.so> <json: {"guid": ..., "vr": {name: vr}, "roles": {role: name}}> <case>

The roles name the variables a case abuses, so one set of cases serves every
FMU: "output" (a Real output), "input" (a Real input bounded to +-0.7: the
steering angle), "input2" (another Real input), "force" (a force input),
"param" (a fixed parameter with minimum 1), "init_param" (a parameter with
minimum 0, set in initialization mode), "trace" (outputs compared bit for
bit), "diverge" (an input that makes the state diverge, or null).

Runs one case, prints one JSON object (the outcome) on the last stdout line,
and exits normally. If the library crashed the process, the parent sees a
signal instead of an exit code, and the test fails.

Only ctypes, no fmpy: the point is to call the C functions exactly as a
careless C host would, in any order, with any values.

The logger callback is variadic in C (fmi2CallbackLogger). ctypes cannot
make a variadic callback, but the FMU always calls it as
logger(env, name, status, category, "%s", message); on x86_64 System V the
variadic arguments travel in the same registers as fixed ones, so a callback
with a fixed sixth `const char*` receives the message.
"""

import ctypes as C
import json
import math
import struct
import sys
import threading

OK, WARNING, DISCARD, ERROR, FATAL = range(5)

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.c_char_p)


class Callbacks(C.Structure):
    _fields_ = [
        ("logger", LOGGER),
        ("allocateMemory", C.c_void_p),
        ("freeMemory", C.c_void_p),
        ("stepFinished", C.c_void_p),
        ("componentEnvironment", C.c_void_p),
    ]


MESSAGES = []
_lock = threading.Lock()


def _log(env, name, status, category, fmt, message):
    with _lock:
        MESSAGES.append(
            {
                "status": status,
                "instance": (name or b"").decode(),
                "category": (category or b"").decode(),
                "format": (fmt or b"").decode(),
                "message": (message or b"").decode(),
            }
        )


_logger = LOGGER(_log)
CALLBACKS = Callbacks(_logger, None, None, None, None)

P = C.c_void_p
U = C.POINTER(C.c_uint)
S = C.c_size_t
I = C.c_int
D = C.c_double

SIGNATURES = {
    "fmi2GetTypesPlatform": (C.c_char_p, []),
    "fmi2GetVersion": (C.c_char_p, []),
    "fmi2SetDebugLogging": (I, [P, I, S, C.POINTER(C.c_char_p)]),
    "fmi2Instantiate": (P, [C.c_char_p, I, C.c_char_p, C.c_char_p, C.POINTER(Callbacks), I, I]),
    "fmi2FreeInstance": (None, [P]),
    "fmi2SetupExperiment": (I, [P, I, D, D, I, D]),
    "fmi2EnterInitializationMode": (I, [P]),
    "fmi2ExitInitializationMode": (I, [P]),
    "fmi2Terminate": (I, [P]),
    "fmi2Reset": (I, [P]),
    "fmi2GetReal": (I, [P, U, S, C.POINTER(D)]),
    "fmi2GetInteger": (I, [P, U, S, C.POINTER(I)]),
    "fmi2GetBoolean": (I, [P, U, S, C.POINTER(I)]),
    "fmi2GetString": (I, [P, U, S, C.POINTER(C.c_char_p)]),
    "fmi2SetReal": (I, [P, U, S, C.POINTER(D)]),
    "fmi2SetInteger": (I, [P, U, S, C.POINTER(I)]),
    "fmi2SetBoolean": (I, [P, U, S, C.POINTER(I)]),
    "fmi2SetString": (I, [P, U, S, C.POINTER(C.c_char_p)]),
    "fmi2GetFMUstate": (I, [P, C.POINTER(P)]),
    "fmi2SetFMUstate": (I, [P, P]),
    "fmi2FreeFMUstate": (I, [P, C.POINTER(P)]),
    "fmi2SerializedFMUstateSize": (I, [P, P, C.POINTER(S)]),
    "fmi2SerializeFMUstate": (I, [P, P, C.c_char_p, S]),
    "fmi2DeSerializeFMUstate": (I, [P, C.c_char_p, S, C.POINTER(P)]),
    "fmi2GetDirectionalDerivative": (I, [P, U, S, U, S, C.POINTER(D), C.POINTER(D)]),
    "fmi2SetRealInputDerivatives": (I, [P, U, S, C.POINTER(I), C.POINTER(D)]),
    "fmi2GetRealOutputDerivatives": (I, [P, U, S, C.POINTER(I), C.POINTER(D)]),
    "fmi2DoStep": (I, [P, D, D, I]),
    "fmi2CancelStep": (I, [P]),
    "fmi2GetStatus": (I, [P, I, C.POINTER(I)]),
    "fmi2GetRealStatus": (I, [P, I, C.POINTER(D)]),
    "fmi2GetIntegerStatus": (I, [P, I, C.POINTER(I)]),
    "fmi2GetBooleanStatus": (I, [P, I, C.POINTER(I)]),
    "fmi2GetStringStatus": (I, [P, I, C.POINTER(C.c_char_p)]),
}


def load(path):
    lib = C.CDLL(path)
    for name, (res, args) in SIGNATURES.items():
        f = getattr(lib, name)
        f.restype = res
        f.argtypes = args
    return lib


def uints(values):
    return (C.c_uint * len(values))(*values)


def doubles(values):
    return (C.c_double * len(values))(*values)


class Fmu:
    """One instance; `s` collects the statuses of the calls."""

    def __init__(self, lib, guid, name="abuse", fmu_type=1, callbacks=CALLBACKS):
        self.lib = lib
        cb = C.byref(callbacks) if callbacks is not None else None
        g = guid.encode() if guid is not None else None
        n = name.encode() if name is not None else None
        self.c = lib.fmi2Instantiate(n, fmu_type, g, b"file:///tmp", cb, 0, 0)

    def free(self):
        if self.c:
            self.lib.fmi2FreeInstance(self.c)
            self.c = None

    def setup(self, start=0.0, stop=None):
        return self.lib.fmi2SetupExperiment(self.c, 0, 0.0, start, int(stop is not None), stop or 0.0)

    def init(self, start=0.0, stop=None):
        return [self.setup(start, stop), self.lib.fmi2EnterInitializationMode(self.c), self.lib.fmi2ExitInitializationMode(self.c)]

    def get(self, vrs):
        out = (C.c_double * len(vrs))()
        s = self.lib.fmi2GetReal(self.c, uints(vrs), len(vrs), out)
        return s, list(out)

    def set(self, vrs, values):
        return self.lib.fmi2SetReal(self.c, uints(vrs), len(vrs), doubles(values))

    def step(self, t, h):
        return self.lib.fmi2DoStep(self.c, t, h, 1)


def bits(x):
    return struct.unpack("<Q", struct.pack("<d", x))[0]


# ---------------------------------------------------------------------------
# Cases: each returns a JSON-serializable outcome


def case_null_instance(lib, guid, vr):
    n = None
    v = uints([0])
    r = (C.c_double * 1)()
    i = (C.c_int * 1)()
    s = (C.c_char_p * 1)()
    st = P()
    size = S()
    buf = C.create_string_buffer(8)
    k = (C.c_int * 1)()
    lib.fmi2FreeInstance(None)
    calls = {
        "fmi2SetDebugLogging": lambda: lib.fmi2SetDebugLogging(n, 1, 0, None),
        "fmi2SetupExperiment": lambda: lib.fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
        "fmi2EnterInitializationMode": lambda: lib.fmi2EnterInitializationMode(n),
        "fmi2ExitInitializationMode": lambda: lib.fmi2ExitInitializationMode(n),
        "fmi2Terminate": lambda: lib.fmi2Terminate(n),
        "fmi2Reset": lambda: lib.fmi2Reset(n),
        "fmi2GetReal": lambda: lib.fmi2GetReal(n, v, 1, r),
        "fmi2GetInteger": lambda: lib.fmi2GetInteger(n, v, 1, i),
        "fmi2GetBoolean": lambda: lib.fmi2GetBoolean(n, v, 1, i),
        "fmi2GetString": lambda: lib.fmi2GetString(n, v, 1, s),
        "fmi2SetReal": lambda: lib.fmi2SetReal(n, v, 1, r),
        "fmi2SetInteger": lambda: lib.fmi2SetInteger(n, v, 1, i),
        "fmi2SetBoolean": lambda: lib.fmi2SetBoolean(n, v, 1, i),
        "fmi2SetString": lambda: lib.fmi2SetString(n, v, 1, s),
        "fmi2GetFMUstate": lambda: lib.fmi2GetFMUstate(n, C.byref(st)),
        "fmi2SetFMUstate": lambda: lib.fmi2SetFMUstate(n, st),
        "fmi2FreeFMUstate": lambda: lib.fmi2FreeFMUstate(n, C.byref(st)),
        "fmi2SerializedFMUstateSize": lambda: lib.fmi2SerializedFMUstateSize(n, st, C.byref(size)),
        "fmi2SerializeFMUstate": lambda: lib.fmi2SerializeFMUstate(n, st, buf, 8),
        "fmi2DeSerializeFMUstate": lambda: lib.fmi2DeSerializeFMUstate(n, buf, 8, C.byref(st)),
        "fmi2GetDirectionalDerivative": lambda: lib.fmi2GetDirectionalDerivative(n, v, 1, v, 1, r, r),
        "fmi2SetRealInputDerivatives": lambda: lib.fmi2SetRealInputDerivatives(n, v, 1, k, r),
        "fmi2GetRealOutputDerivatives": lambda: lib.fmi2GetRealOutputDerivatives(n, v, 1, k, r),
        "fmi2DoStep": lambda: lib.fmi2DoStep(n, 0.0, 0.01, 1),
        "fmi2CancelStep": lambda: lib.fmi2CancelStep(n),
        "fmi2GetStatus": lambda: lib.fmi2GetStatus(n, 0, k),
        "fmi2GetRealStatus": lambda: lib.fmi2GetRealStatus(n, 2, r),
        "fmi2GetIntegerStatus": lambda: lib.fmi2GetIntegerStatus(n, 0, k),
        "fmi2GetBooleanStatus": lambda: lib.fmi2GetBooleanStatus(n, 3, k),
        "fmi2GetStringStatus": lambda: lib.fmi2GetStringStatus(n, 0, s),
    }
    return {name: f() for name, f in calls.items()}


def case_instantiate(lib, guid, vr):
    out = {}
    for label, kwargs in {
        "good": {},
        "wrong_guid": {"guid": "{00000000-0000-0000-0000-000000000000}"},
        "null_guid": {"guid": None},
        "model_exchange": {"fmu_type": 0},
        "bad_type": {"fmu_type": 7},
        "null_name": {"name": None},
        "empty_name": {"name": ""},
        "null_callbacks": {"callbacks": None},
    }.items():
        before = len(MESSAGES)
        args = {"guid": guid, **kwargs}
        f = Fmu(lib, **args)
        out[label] = {"null": not f.c, "messages": [m["message"] for m in MESSAGES[before:]]}
        f.free()
    out["formats"] = sorted({m["format"] for m in MESSAGES})
    return out


def case_out_of_order(lib, guid, vr):
    """Each sequence on a fresh instance: the statuses of all calls."""
    L = lib
    seqs = {
        "step_before_init": lambda f: [f.step(0.0, 0.01)],
        "exit_before_enter": lambda f: [L.fmi2ExitInitializationMode(f.c)],
        "terminate_before_init": lambda f: [L.fmi2Terminate(f.c)],
        "enter_twice": lambda f: [L.fmi2EnterInitializationMode(f.c), L.fmi2EnterInitializationMode(f.c)],
        "setup_after_init": lambda f: f.init() + [f.setup()],
        "step_in_init_mode": lambda f: [L.fmi2EnterInitializationMode(f.c), f.step(0.0, 0.01)],
        "get_before_init": lambda f: [f.get([vr["output"]])[0]],
        "step_after_terminate": lambda f: f.init() + [f.step(0.0, 0.01), L.fmi2Terminate(f.c), f.step(0.01, 0.01)],
        "terminate_twice": lambda f: f.init() + [L.fmi2Terminate(f.c), L.fmi2Terminate(f.c)],
        "cancel_step": lambda f: f.init() + [L.fmi2CancelStep(f.c)],
        "fixed_param_after_init": lambda f: f.init() + [f.set([vr["param"]], [17000.0])],
        "set_output": lambda f: f.init() + [f.set([vr["output"]], [3.0])],
        "reset_then_again": lambda f: f.init()
        + [f.step(0.0, 0.01), L.fmi2Reset(f.c)]
        + f.init()
        + [f.step(0.0, 0.01)],
    }
    out = {}
    for name, seq in seqs.items():
        before = len(MESSAGES)
        f = Fmu(lib, guid, name)
        out[name] = {"statuses": seq(f), "messages": [m["message"] for m in MESSAGES[before:]]}
        f.free()
    return out


def case_bad_values(lib, guid, vr):
    out = {}

    def run(name, calls):
        before = len(MESSAGES)
        f = Fmu(lib, guid, name)
        statuses = calls(f)
        out[name] = {"statuses": statuses, "messages": [m["message"] for m in MESSAGES[before:]]}
        f.free()

    nan, inf = math.nan, math.inf
    run("step_zero", lambda f: f.init() + [f.step(0.0, 0.0)])
    run("step_negative", lambda f: f.init() + [f.step(0.0, -0.01)])
    run("step_nan", lambda f: f.init() + [f.step(0.0, nan)])
    run("comm_point_mismatch", lambda f: f.init() + [f.step(0.0, 0.01), f.step(0.5, 0.01)])
    run("past_stop_time", lambda f: f.init(stop=0.02) + [f.step(0.0, 0.01), f.step(0.01, 0.01), f.step(0.02, 0.01)])
    run("nan_steer", lambda f: f.init() + [f.set([vr["input"]], [nan])])
    run("inf_speed_ref", lambda f: f.init() + [f.set([vr["input2"]], [inf])])
    run("nan_hinge_force", lambda f: f.init() + [f.set([vr["force"]], [nan])])
    run("steer_out_of_range", lambda f: f.init() + [f.set([vr["input"]], [3.0])])
    run("negative_mass", lambda f: [f.set([vr["param"]], [-16000.0])])
    run("negative_stiffness_in_init", lambda f: [f.setup(), lib.fmi2EnterInitializationMode(f.c), f.set([vr["init_param"]], [-1.0])])
    run("unknown_vr", lambda f: f.init() + [f.get([vr["output"], 123456])[0]])
    run("boolean_of_a_real", lambda f: f.init() + [lib.fmi2GetBoolean(f.c, uints([vr["output"]]), 1, (C.c_int * 1)())])
    run("integer_of_a_real", lambda f: f.init() + [lib.fmi2GetInteger(f.c, uints([vr["output"]]), 1, (C.c_int * 1)())])
    run("null_vr_array", lambda f: f.init() + [lib.fmi2GetReal(f.c, None, 3, (C.c_double * 3)())])
    run("null_value_array", lambda f: f.init() + [lib.fmi2SetReal(f.c, uints([vr["input"]]), 1, None)])
    run("zero_length_null_arrays", lambda f: f.init() + [lib.fmi2GetReal(f.c, None, 0, None), lib.fmi2SetReal(f.c, None, 0, None)])
    run("unknown_log_category", lambda f: [lib.fmi2SetDebugLogging(f.c, 1, 1, (C.c_char_p * 1)(b"logNope"))])
    run("known_log_categories", lambda f: [lib.fmi2SetDebugLogging(f.c, 1, 2, (C.c_char_p * 2)(b"logEvents", b"logStatusWarning"))])
    run("stop_before_start", lambda f: [f.setup(start=1.0, stop=0.5)])
    if "diverge" in vr:
        run(
            "diverging_hinge_force",
            lambda f: f.init() + [f.set([vr["diverge"]], [1e300]), f.step(0.0, 0.01), f.get([vr["output"]])[0]],
        )
    return out


def case_error_state(lib, guid, vr):
    """After an error only getters, state functions, fmi2Reset and fmi2FreeInstance work."""
    f = Fmu(lib, guid, "err")
    init = f.init()
    st = P()
    before = [f.step(0.0, 0.01), lib.fmi2GetFMUstate(f.c, C.byref(st))]
    into = f.step(1.0, 0.01)  # mismatch: error state
    refused = {
        "doStep": f.step(0.01, 0.01),
        "setReal": f.set([vr["input"]], [0.0]),
        "enterInit": lib.fmi2EnterInitializationMode(f.c),
        "terminate": lib.fmi2Terminate(f.c),
    }
    failed = P()
    allowed = {
        "getReal": f.get([vr["output"]])[0],
        "getFMUstate": lib.fmi2GetFMUstate(f.c, C.byref(failed)),
        "freeFMUstate_of_failed": lib.fmi2FreeFMUstate(f.c, C.byref(failed)),
        "setFMUstate": lib.fmi2SetFMUstate(f.c, st),
        "doStep_after_restore": f.step(0.01, 0.01),
    }
    f.step(5.0, 0.01)  # error again
    allowed["reset"] = lib.fmi2Reset(f.c)
    allowed["init_after_reset"] = f.init()
    allowed["doStep_after_reset"] = f.step(0.0, 0.01)
    allowed["freeFMUstate"] = lib.fmi2FreeFMUstate(f.c, C.byref(st))
    f.free()
    return {"init": init, "before": before, "into": into, "refused": refused, "allowed": allowed}


def simulate(f, vr, steps, t0=0.0, h=0.01):
    outs = vr.many("trace")
    trace = []
    for k in range(steps):
        s = f.step(t0 + k * h, h)
        if s != OK:
            return {"status": s, "at": k}
        trace.extend(bits(x) for x in f.get(outs)[1])
    return trace


def case_fmu_state(lib, guid, vr):
    f = Fmu(lib, guid, "state")
    f.init()
    f.set([vr["input2"], vr["input"]], [2.8, 0.05])
    simulate(f, vr, 100)
    st = P()
    got = lib.fmi2GetFMUstate(f.c, C.byref(st))
    size = S()
    size_status = lib.fmi2SerializedFMUstateSize(f.c, st, C.byref(size))
    buf = C.create_string_buffer(size.value)
    ser = lib.fmi2SerializeFMUstate(f.c, st, buf, size.value)
    first = simulate(f, vr, 100, t0=1.0)
    restored = lib.fmi2SetFMUstate(f.c, st)
    second = simulate(f, vr, 100, t0=1.0)
    # a second instance from the serialized bytes
    g = Fmu(lib, guid, "copy")
    g.init()
    st2 = P()
    des = lib.fmi2DeSerializeFMUstate(g.c, buf, size.value, C.byref(st2))
    set2 = lib.fmi2SetFMUstate(g.c, st2)
    third = simulate(g, vr, 100, t0=1.0)
    # garbage and truncated bytes
    st3 = P()
    garbage = lib.fmi2DeSerializeFMUstate(g.c, b"\xff" * 64, 64, C.byref(st3))
    g.free()
    h = Fmu(lib, guid, "trunc")
    h.init()
    truncated = lib.fmi2DeSerializeFMUstate(h.c, buf, size.value // 2, C.byref(st3))
    h.free()
    small = C.create_string_buffer(4)
    too_small = lib.fmi2SerializeFMUstate(f.c, st, small, 4)
    freed = [lib.fmi2FreeFMUstate(f.c, C.byref(st)), st.value is None]
    f.free()
    return {
        "statuses": [got, size_status, ser, restored, des, set2],
        "size": size.value,
        "same_after_restore": first == second,
        "same_in_other_instance": first == third,
        "garbage": garbage,
        "garbage_state_null": st3.value is None,
        "truncated": truncated,
        "too_small": too_small,
        "freed": freed,
    }


def case_threads(lib, guid, vr):
    """Instances stepped on parallel threads (ctypes releases the GIL during
    the calls) give bit-identical results to serial runs."""
    inputs = [(2.8, 0.0), (1.0, 0.1), (2.0, -0.05), (3.0, 0.02)]

    def run(i, speed, steer):
        f = Fmu(lib, guid, f"t{i}")
        f.init()
        f.set([vr["input2"], vr["input"]], [speed, steer])
        trace = simulate(f, vr, 300)
        f.free()
        return trace

    serial = [run(i, *u) for i, u in enumerate(inputs)]
    parallel = [None] * len(inputs)

    def worker(i):
        parallel[i] = run(i, *inputs[i])

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(len(inputs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return {
        "identical": [s == p for s, p in zip(serial, parallel)],
        "distinct": serial[0] != serial[1],
        "lengths": [len(s) if isinstance(s, list) else s for s in serial],
    }


def case_info(lib, guid, vr):
    return {"version": lib.fmi2GetVersion().decode(), "platform": lib.fmi2GetTypesPlatform().decode()}


class Roles(dict):
    """vr[role]: the value reference of the variable playing `role`;
    vr.many(role): those of a list of variables."""

    def __init__(self, vr, roles):
        super().__init__({role: vr[name] for role, name in roles.items() if isinstance(name, str)})
        self.lists = {role: [vr[n] for n in names] for role, names in roles.items() if isinstance(names, list)}

    def many(self, role):
        return self.lists[role]


def main():
    path, meta, case = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3]
    lib = load(path)
    vr = Roles(meta["vr"], meta["roles"])
    outcome = globals()[f"case_{case}"](lib, meta["guid"], vr)
    outcome["_log"] = MESSAGES[-200:]
    sys.stdout.flush()
    print(json.dumps(outcome))


if __name__ == "__main__":
    main()
