"""The mechanics installs and runs without the imaging extra (scikit-image, tifffile,
trackpy), and asking for an image measurement without it says what to install."""

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
IMAGING = ("skimage", "tifffile", "trackpy")

# a Python in which the imaging extra's packages cannot be imported, as on a machine
# where only `pip install nucdeform` ran
WITHOUT_IMAGING = f"""
import sys
from importlib.abc import MetaPathFinder

class Absent(MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {IMAGING!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}")
        return None

sys.meta_path.insert(0, Absent())
"""


def run_without_imaging(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WITHOUT_IMAGING + code], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)  # fmt: skip


def test_the_package_s_dependencies_leave_the_imaging_extra_out():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {dependency.split(">")[0].split("=")[0].strip() for dependency in project["dependencies"]}
    assert not names & {"scikit-image", "tifffile", "trackpy"}
    extra = {dependency.split(">")[0] for dependency in project["optional-dependencies"]["imaging"]}
    assert extra == {"scikit-image", "tifffile", "trackpy"}
    readme = (ROOT / "README.md").read_text().splitlines()
    assert '".[imaging]"' in readme[3]  # the first command installs what the tutorial needs


def test_the_mechanics_imports_and_solves_without_the_imaging_extra():
    done = run_without_imaging(
        """
import nucdeform
from nucdeform import api, cli, orchestration, kinetics, verification  # every layer but imaging
from nucdeform.orchestration import fitting, sweeps, reproduce
result = nucdeform.solve(mesh__size_um=0.6)
assert result.converged, result.message
print("aspect ratio", result.quantities.aspect_ratio)
assert not any(name.split(".")[0] in ("skimage", "tifffile", "trackpy") for name in sys.modules)
"""
    )
    assert done.returncode == 0, done.stderr
    assert "aspect ratio" in done.stdout


def test_measure_without_the_imaging_extra_says_what_to_install(tmp_path):
    done = run_without_imaging(
        f"""
from nucdeform.cli import main
sys.exit(main(["measure", "nuclei", {str(tmp_path / "nuclei.tif")!r}, "--out", {str(tmp_path)!r}]))
"""
    )
    assert done.returncode == 2
    assert 'pip install "nucdeform[imaging]"' in done.stderr and "Traceback" not in done.stderr
