"""Every example runs (as a user would run it), on coarse settings, and prints its result."""
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("script, args, expected", [
    ("paper_case.py", ["0.6"], "c/a = 1.9"),
    ("fit_modulus.py", [], "E_s = "),
    ("measure_image.py", [], "for nucdeform fit: c/a = 1.74"),
])
def test_example_runs(script, args, expected, tmp_path):
    extra = [str(tmp_path / "out")] if script in ("fit_modulus.py", "measure_image.py") else []
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args, *extra], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert expected in done.stdout
