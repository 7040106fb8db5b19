"""The packaged archives: layout of each .fmu and what its binary exports."""

import shutil
import subprocess
import zipfile

import pytest

from conftest import fmu_file

FMUS = ["tractor", "hopper", "seeder", "seed001"]

# Every function of the FMI 2.0 common and co-simulation interfaces (fmi2Functions.h).
FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal",
    "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}


@pytest.mark.parametrize("name", FMUS)
def test_archive_holds_description_and_linux64_binary(name):
    """The archive has modelDescription.xml and binaries/linux64/<modelIdentifier>.so."""
    with zipfile.ZipFile(fmu_file(name)) as z:
        names = set(z.namelist())
    assert "modelDescription.xml" in names
    assert f"binaries/linux64/{name}.so" in names


@pytest.mark.parametrize("name", FMUS)
def test_binary_exports_exactly_the_fmi2_functions(name, tmp_path):
    """The dynamic symbol table of the .so (nm -D) defines every FMI 2.0
    co-simulation function and nothing else, so two FMUs never clash in one
    process and no Rust internals leak."""
    nm = shutil.which("nm")
    assert nm, "nm (binutils) is needed to read the exported symbols"
    with zipfile.ZipFile(fmu_file(name)) as z:
        so = z.extract(f"binaries/linux64/{name}.so", tmp_path)
    out = subprocess.run([nm, "-D", "--defined-only", so], check=True, capture_output=True, text=True)
    exported = {line.split()[-1] for line in out.stdout.splitlines() if line.strip()}
    assert exported == FMI2_CS_FUNCTIONS, sorted(exported ^ FMI2_CS_FUNCTIONS)
