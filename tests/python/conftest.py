"""Shared fixtures of the fmpy tests.

The FMUs under test are the ones `cargo xtask package` leaves in target/fmu/.
A missing FMU is a test failure (not a skip) with the command that builds it.
"""

import pathlib
import zipfile

import pytest
from fmpy import read_model_description

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"


def stale_inputs(path: pathlib.Path) -> list[str]:
    """The sources of the FMU at `path` (listed in <id>.inputs by
    `cargo xtask package`, relative to the workspace root) that changed
    after it was packaged or are gone; the list itself if it is missing."""
    inputs = path.with_suffix(".inputs")
    if not inputs.is_file():
        return [inputs.name]
    packaged = path.stat().st_mtime
    stale = []
    for line in inputs.read_text().splitlines():
        source = ROOT / line
        if line and (not source.is_file() or source.stat().st_mtime > packaged):
            stale.append(line)
    return stale


def fmu_file(name: str) -> pathlib.Path:
    """target/fmu/<name>.fmu, packaged from the current sources, or a test
    failure that says how to build it."""
    path = FMU_DIR / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: run `cargo xtask package` in {ROOT} first",
            pytrace=False,
        )
    stale = stale_inputs(path)
    if stale:
        pytest.fail(
            f"{path} was packaged before its sources changed ({', '.join(stale[:5])}): "
            f"run `cargo xtask package` in {ROOT} first",
            pytrace=False,
        )
    return path


@pytest.fixture(scope="session")
def fmu_path():
    """Factory: fmu_path('hopper') -> path of target/fmu/hopper.fmu."""
    return fmu_file


@pytest.fixture(scope="session")
def tractor_fmu() -> pathlib.Path:
    return fmu_file("tractor")


@pytest.fixture(scope="session")
def hopper_fmu() -> pathlib.Path:
    return fmu_file("hopper")


@pytest.fixture(scope="session")
def seeder_fmu() -> pathlib.Path:
    return fmu_file("seeder")


def start_values(path) -> dict:
    """Start values of the modelDescription's variables, as floats where numeric."""
    out = {}
    for v in read_model_description(str(path)).modelVariables:
        if v.start is None:
            continue
        try:
            out[v.name] = float(v.start)
        except ValueError:
            out[v.name] = v.start
    return out


@pytest.fixture(scope="session")
def tractor_start(tractor_fmu) -> dict:
    """Parameter defaults of tractor.fmu, read from its modelDescription.xml."""
    return start_values(tractor_fmu)


def fmu_binary(name: str, tmp_path_factory) -> pathlib.Path:
    """The shared library of target/fmu/<name>.fmu, extracted to a temporary directory."""
    path = fmu_file(name)
    md = read_model_description(str(path))
    member = f"binaries/linux64/{md.coSimulation.modelIdentifier}.so"
    out = tmp_path_factory.mktemp(f"{name}_unzipped")
    with zipfile.ZipFile(path) as z:
        z.extract(member, out)
    return out / member

