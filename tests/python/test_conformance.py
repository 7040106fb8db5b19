"""FMI 2.0 conformance of the master against fmpy (issue 11).

The master's own test FMUs of master/tests/fixtures (C, built here as the
Rust tests build them) stand for the Reference FMUs: `stair` (Stair: ends
the simulation with fmi2Discard + fmi2Terminated), `ball` (BouncingBall
without the floor: outputs with initial="exact", units on
<TypeDefinitions>, an exact free fall at any step size). Each case runs in
fmpy and in `master run` on the same .fmu and compares the results.

Tolerances: the fixtures compute the same floating-point operations in
the same order whoever calls them, so fmpy and the master agree bit for
bit where they call the FMU with the same communication points; 1e-12 is
allowed where the two masters compute those points differently (fmpy
accumulates time += step, the master computes start + n * step).
"""

import csv
import pathlib
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "master" / "tests" / "fixtures"
IDENTIFIERS = {"stair": "Stair", "ball": "Ball"}
G = 9.81


def build_fmu(model: str, out_dir: pathlib.Path, edit=lambda xml: xml) -> pathlib.Path:
    """Compile fixtures/<model>/<model>.c into an .fmu under out_dir (its
    modelDescription passed through `edit`)."""
    ident = IDENTIFIERS[model]
    folder = out_dir / f"{model}-unpacked"
    binary = folder / "binaries" / "linux64" / f"{ident}.so"
    binary.parent.mkdir(parents=True, exist_ok=True)
    cc = shutil.which("cc") or "gcc"
    subprocess.run(
        [cc, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror",
         "-fvisibility=hidden", "-o", str(binary),
         str(FIXTURES / model / f"{model}.c"), "-lm"],
        check=True,
    )
    xml = (FIXTURES / model / "modelDescription.xml").read_text()
    (folder / "modelDescription.xml").write_text(edit(xml))
    fmu = out_dir / f"{model}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        for p in sorted(folder.rglob("*")):
            z.write(p, p.relative_to(folder).as_posix())
    return fmu


@pytest.fixture(scope="session")
def master_exe() -> pathlib.Path:
    """The master binary, built from the current sources (a no-op after
    `cargo test`)."""
    subprocess.run(["cargo", "build", "-q", "-p", "master"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "master"


@pytest.fixture(scope="session")
def fmus(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("conformance_fmus")
    fixed = d / "fixed"
    fixed.mkdir()
    return {
        "stair": build_fmu("stair", d),
        "ball": build_fmu("ball", d),
        "ball_fixed": build_fmu(
            "ball", fixed,
            lambda x: x.replace('canHandleVariableCommunicationStepSize="true"',
                                'canHandleVariableCommunicationStepSize="false"'),
        ),
    }


def run_master(master_exe, tmp_path, element, fmu, params="", run='stop="1" step="0.01"',
               args=()):
    """`master run` of one element; returns (exit code, stderr, columns)."""
    params_xml = "".join(f'<param name="{k}" value="{v}"/>' for k, v in dict(params or {}).items())
    layout = tmp_path / "layout.xml"
    layout.write_text(
        f'<layout name="conformance">\n'
        f'<element name="{element}" fmu="{fmu}">{params_xml}</element>\n'
        f'<run {run}><record every="1"/></run>\n</layout>\n'
    )
    out = tmp_path / "out.csv"
    p = subprocess.run(
        [str(master_exe), "run", str(layout), "--out", str(out), *args],
        capture_output=True, text=True,
        env={"MASTER_FMU_CACHE": str(tmp_path / "cache"), "PATH": "/usr/bin:/bin"},
    )
    cols = {}
    if out.exists():
        with out.open() as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        cols = {h: np.array([float(r[i]) for r in body]) for i, h in enumerate(header)}
    return p.returncode, p.stderr, cols


def test_stop_request_matches_fmpy(master_exe, fmus, tmp_path):
    # fmpy: after fmi2Discard with fmi2Terminated it samples at
    # fmi2LastSuccessfulTime and ends; the master does the same, exit 0
    r = simulate_fmu(str(fmus["stair"]), stop_time=2.0, output_interval=0.1)
    code, err, m = run_master(master_exe, tmp_path, "st", fmus["stair"],
                              run='stop="2" step="0.1"')
    assert code == 0, err
    assert r["time"][-1] == 1.25
    assert m["time"][-1] == 1.25
    assert len(m["time"]) == len(r["time"]) == 14
    assert np.allclose(m["time"], r["time"], rtol=0, atol=1e-12)
    assert np.array_equal(m["st.counter"], r["counter"].astype(float))
    assert np.allclose(m["st.t"], r["t"], rtol=0, atol=1e-12)
    assert "by element 'st'" in err


def test_initial_exact_start_values_match_fmpy(master_exe, fmus, tmp_path):
    # h and v are outputs with initial="exact": fmpy sets them, so does
    # the master; both against the closed form h0 + v0 t - g t^2 / 2
    start = {"h": 5.0, "v": 2.0}
    r = simulate_fmu(str(fmus["ball"]), stop_time=1.0, output_interval=0.01,
                     start_values=start)
    code, err, m = run_master(master_exe, tmp_path, "b", fmus["ball"], params=start)
    assert code == 0, err
    assert len(m["time"]) == len(r["time"]) == 101
    assert np.allclose(m["time"], r["time"], rtol=0, atol=1e-12)
    assert np.abs(m["b.h"] - r["h"]).max() <= 1e-12
    assert np.abs(m["b.v"] - r["v"]).max() <= 1e-12
    t = m["time"]
    assert np.abs(m["b.h"] - (5.0 + 2.0 * t - 0.5 * G * t**2)).max() <= 1e-12


def test_last_shorter_step_matches_fmpy(master_exe, fmus, tmp_path):
    # stop 1 at a 0.4 s step: fmpy (canHandleVariableCommunicationStepSize)
    # takes a last step of 0.2 s, and so does the master
    r = simulate_fmu(str(fmus["ball"]), stop_time=1.0, output_interval=0.4)
    code, err, m = run_master(master_exe, tmp_path, "b", fmus["ball"],
                              run='stop="1" step="0.4"')
    assert code == 0, err
    assert list(m["time"]) == [0.0, 0.4, 0.8, 1.0]
    assert np.allclose(r["time"], m["time"], rtol=0, atol=1e-12)
    assert np.abs(m["b.h"] - r["h"]).max() <= 1e-12
    assert abs(m["b.last_step"][-1] - 0.2) <= 1e-12
    assert abs(r["last_step"][-1] - 0.2) <= 1e-12


def test_fixed_step_fmu_off_the_grid(master_exe, fmus, tmp_path):
    # an FMU that cannot vary its step: fmpy silently ends at 0.8 s of a
    # 1 s run; the master refuses the run before it starts, naming the
    # element and the capability (the deliberate difference)
    r = simulate_fmu(str(fmus["ball_fixed"]), stop_time=1.0, output_interval=0.4)
    assert r["time"][-1] == pytest.approx(0.8)
    code, err, m = run_master(master_exe, tmp_path, "fixed", fmus["ball_fixed"],
                              run='stop="1" step="0.4"')
    assert code == 2, err
    assert "element 'fixed'" in err
    assert "canHandleVariableCommunicationStepSize" in err


def test_type_definition_units_match_fmpy(master_exe, fmus):
    # fmpy reads a variable's unit from its declaredType; `master info`
    # shows the same
    md = read_model_description(str(fmus["ball"]))
    fmpy_units = {
        v.name: v.unit or (v.declaredType.unit if v.declaredType else None)
        for v in md.modelVariables
    }
    info = subprocess.run([str(master_exe), "info", str(fmus["ball"])],
                          capture_output=True, text=True, check=True).stdout
    for name in ["h", "v", "g", "a_ext", "last_step"]:
        line = next(l for l in info.splitlines() if l.split() and l.split()[0] == name)
        assert fmpy_units[name] in line.split(), (name, fmpy_units[name], line)
