"""Master vs fmpy on the same FMU, measured in the same run.

Runs target/fmu/tractor.fmu for 20 s at a 1 ms communication step with
speed_ref = 2.8 m/s, recording ten outputs at every step, once with fmpy's
simulate_fmu and once with `master run bench/tractor-alone.xml`, and prints
both wall times (best of three) and their ratio. fmpy's co-simulation
communication step is its output interval, so both record every 1 ms step.
Run it with `cargo xtask bench`.
"""

import pathlib
import subprocess
import sys
import tempfile
import time

from fmpy import simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU = ROOT / "target" / "fmu" / "tractor.fmu"
MASTER = ROOT / "target" / "release" / "master"
OUTPUTS = ["x", "y", "speed"] + [f"wheel[{i}].omega" for i in range(1, 5)] + [
    "wheel[1].deflection", "wheel[3].deflection", "drive_force"]
STOP, STEP = 20.0, 1e-3


def best_of(n, run):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times)


def fmpy_run():
    simulate_fmu(str(FMU), fmi_type="CoSimulation", stop_time=STOP, step_size=STEP,
                 output_interval=STEP, start_values={"speed_ref": 2.8}, output=OUTPUTS)


def master_run():
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([str(MASTER), "run", str(ROOT / "bench" / "tractor-alone.xml"),
                        "--out", str(pathlib.Path(d) / "r.csv"), "--stop", str(STOP)],
                       check=True, capture_output=True)


def main():
    for path in (FMU, MASTER):
        if not path.exists():
            sys.exit(f"{path} is missing: run `cargo xtask bench` (it builds both)")
    t_fmpy = best_of(3, fmpy_run)
    t_master = best_of(3, master_run)
    print(f"tractor.fmu, {STOP:g} s at {STEP * 1e3:g} ms, 10 outputs every step (best of 3)")
    print(f"fmpy simulate_fmu  {t_fmpy:8.3f} s  ({STOP / t_fmpy:7.1f}x real time)")
    print(f"master run         {t_master:8.3f} s  ({STOP / t_master:7.1f}x real time, incl. process start)")
    print(f"master / fmpy      {t_fmpy / t_master:8.1f}x faster")


if __name__ == "__main__":
    main()
