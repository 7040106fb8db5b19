"""Master vs libcosim (the Open Simulation Platform's co-simulation library,
through its Python binding libcosimpy) on the same FMU, measured in the
same run.

Runs target/fmu/tractor.fmu alone for 20 s at a 1 ms communication step
with speed_ref = 2.8 m/s, recording the ten outputs of bench/tractor-alone.xml
to CSV at every step, once with libcosim (a fixed-step execution, the FMU
as a local slave, libcosim's file observer configured by a LogConfig.xml
for those ten variables) and once with `master run bench/tractor-alone.xml`,
in turn, and prints both wall times (best of five) and their ratio.

What each time covers: libcosim's from creating the execution (unpacking
and loading the FMU) to the end of `simulate_until`, in this process;
the master's from starting its process to its exit (the FMU unpacked from
the master's cache). Both write one CSV row per step; libcosim writes six
significant digits per value, the master the shortest text that reads back
as the same double. Run it with `cargo xtask bench` (it installs the
pinned libcosimpy of bench/requirements.txt into .venv-bench).
"""

import pathlib
import subprocess
import sys
import tempfile
import time
from ctypes import POINTER, c_char_p

from libcosimpy import _internal
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

log_output_level(CosimLogLevel.WARNING)

from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU = ROOT / "target" / "fmu" / "tractor.fmu"
MASTER = ROOT / "target" / "release" / "master"
LAYOUT = ROOT / "bench" / "tractor-alone.xml"
OUTPUTS = ["x", "y", "speed"] + [f"wheel[{i}].omega" for i in range(1, 5)] + [
    "wheel[1].deflection", "wheel[3].deflection", "drive_force"]
STOP, STEP = 20.0, 1e-3
RUNS = 5


def file_observer(log_dir, config):
    """libcosim's file observer for the variables of `config` (libcosimpy
    0.0.6 wraps the C function but leaves its constructor commented out)."""
    create = _internal.wrap_function(
        lib=_internal.libcosimc(), funcname="cosim_file_observer_create_from_cfg",
        argtypes=[c_char_p, c_char_p], restype=POINTER(CosimObserver))
    ptr = create(str(log_dir).encode(), str(config).encode())
    if not ptr:
        sys.exit(f"libcosim: cannot create a file observer from {config}")
    return CosimObserver(CosimObserver._CosimObserver__create_key, ptr)


def libcosim_run(work):
    """One run; returns (wall seconds, rows written)."""
    out = pathlib.Path(tempfile.mkdtemp(dir=work))
    config = out / "LogConfig.xml"
    config.write_text(
        '<?xml version="1.0" encoding="utf-8"?>\n<simulators>\n'
        '  <simulator name="tractor" decimationFactor="1">\n'
        + "".join(f'    <variable name="{v}"/>\n' for v in OUTPUTS)
        + "  </simulator>\n</simulators>\n")
    t0 = time.perf_counter()
    execution = CosimExecution.from_step_size(step_size=round(STEP * 1e9))
    slave = execution.add_local_slave(
        local_slave=CosimLocalSlave(fmu_path=str(FMU), instance_name="tractor"))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(slave)}
    if not execution.real_initial_value(slave, refs["speed_ref"], 2.8):
        sys.exit("libcosim: cannot set speed_ref")
    observer = file_observer(out, config)
    execution.add_observer(observer)
    if not execution.simulate_until(round(STOP * 1e9)):
        sys.exit(f"libcosim: the run failed: {execution.status()}")
    del execution, observer  # closes the CSV
    wall = time.perf_counter() - t0
    csvs = list(out.glob("*.csv"))
    rows = sum(1 for _ in csvs[0].open()) - 1 if csvs else 0
    return wall, rows


def master_run(work):
    out = pathlib.Path(tempfile.mkdtemp(dir=work)) / "r.csv"
    t0 = time.perf_counter()
    subprocess.run([str(MASTER), "run", str(LAYOUT), "--out", str(out), "--stop", str(STOP)],
                   check=True, capture_output=True)
    wall = time.perf_counter() - t0
    return wall, sum(1 for _ in out.open()) - 1


def main():
    for path in (FMU, MASTER):
        if not path.exists():
            sys.exit(f"{path} is missing: run `cargo xtask bench` (it builds both)")
    lib, mas = [], []
    with tempfile.TemporaryDirectory() as work:
        for _ in range(RUNS):
            lib.append(libcosim_run(work))
            mas.append(master_run(work))
    t_lib, rows_lib = min(lib)
    t_mas, rows_mas = min(mas)
    print(f"tractor.fmu, {STOP:g} s at {STEP * 1e3:g} ms, 10 outputs to CSV every step "
          f"(best of {RUNS}, run in turn)")
    print(f"libcosim (libcosimpy) {t_lib:8.3f} s  ({STOP / t_lib:7.1f}x real time, "
          f"{rows_lib} rows)")
    print(f"master run            {t_mas:8.3f} s  ({STOP / t_mas:7.1f}x real time, "
          f"{rows_mas} rows, incl. process start)")
    print(f"master / libcosim     {t_lib / t_mas:8.1f}x faster")


if __name__ == "__main__":
    main()
