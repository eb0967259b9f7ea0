"""Command line: bad input exits non-zero before any meshing; configs validate."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from nucdeform.cli import main
from nucdeform.model.parameters import Parameters, load_parameters


def test_bad_set_value_exits_nonzero_before_meshing(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["solve", "--set", "nucleus.poisson_ratio=0.7", "--out", str(out)])
    assert code == 2
    assert "nucleus.poisson_ratio" in capsys.readouterr().err
    assert not out.exists()


def test_non_number_and_unknown_names_are_clear_errors(tmp_path, capsys):
    assert main(["solve", "--set", "actin.length_um=long", "--out", str(tmp_path / "o")]) == 2
    assert "must be a number" in capsys.readouterr().err
    assert main(["solve", "--set", "nucleus.radius=3", "--out", str(tmp_path / "o")]) == 2
    assert "unknown parameter" in capsys.readouterr().err


def test_validate_config(tmp_path, capsys):
    good = Parameters().with_values({"nucleus.youngs_modulus_kPa": 80}).save_toml(tmp_path / "good.toml")
    assert main(["validate-config", str(good)]) == 0
    bad = tmp_path / "bad.toml"
    bad.write_text("[nucleus]\npoisson_ratio = 0.5\n")
    assert main(["validate-config", str(bad)]) == 2
    assert "(-1, 0.5)" in capsys.readouterr().err


def test_show_config_round_trips(tmp_path, capsys):
    assert main(["show-config", "--set", "actin.thickness_um=0.8"]) == 0
    path = tmp_path / "shown.toml"
    path.write_text(capsys.readouterr().out)
    assert load_parameters(path).actin.thickness_um == 0.8


def test_console_script_help_names_units():
    out = subprocess.run([sys.executable, "-m", "nucdeform.cli", "solve", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "kPa" in out.stdout and "um" in out.stdout


def test_the_library_never_switches_the_matplotlib_backend():
    # a notebook keeps its backend: importing the figure modules leaves the chosen one
    import os
    import subprocess
    import sys

    code = "import nucdeform.io.figures, nucdeform.imaging, matplotlib; print(matplotlib.get_backend())"
    env = {**os.environ, "MPLBACKEND": "svg"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip().lower() == "svg"


def test_importing_nucdeform_loads_no_plotting_cluster_or_imaging_library():
    import subprocess
    import sys

    code = (
        "import sys, nucdeform; "
        "print(sorted(m for m in ('matplotlib', 'dask', 'distributed', 'skimage') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_solve_with_an_incompressible_interior_writes_its_quantities(tmp_path, capsys):
    out = tmp_path / "fluid"
    assert main(["solve", "--set", "nucleus.interior=fluid", "--set", "mesh.size_um=0.6", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "interior pressure on the shell" in printed and "nucleus cavity volume / initial" in printed
    data = json.loads((out / "result.json").read_text())  # strict JSON: the infinity as a string
    assert data["parameters"]["nucleus"]["interior_bulk_modulus_kPa"] == "inf"
    assert abs(data["quantities"]["nucleus_volume_ratio"] - 1.0) <= 1e-8
    assert data["quantities"]["interior_pressure_kPa"] > 0


def test_a_nucleus_longer_than_the_tube_is_reported_as_such(tmp_path, capsys):
    code = main(["solve", "--set", "nucleus.interior=fluid", "--set", "nucleus.youngs_modulus_kPa=10",
                 "--set", "mesh.size_um=0.6", "--out", str(tmp_path / "soft")])  # fmt: skip
    assert code == 1
    err = capsys.readouterr().err
    assert "DOES NOT FIT" in err and "past the tube's" in err
    data = json.loads((tmp_path / "soft" / "result.json").read_text())
    assert data["instability"]["kind"] == "does_not_fit" and data["quantities"] == {}


# ------------------------------------------------ the commands' files and lines (moved from the model's tests)
def test_contact_ellipsoid_command_writes_both_energies(tmp_path, capsys):
    code = main(["contact-ellipsoid", "--a", "1.8", "--c", "4.2", "--out", str(tmp_path), "--set", "mesh.size_um=0.6"])
    assert code == 0
    data = json.loads((tmp_path / "contact_ellipsoid.json").read_text())
    assert set(data.pop("versions")) >= {"nucdeform", "felupe"}
    assert data.pop("command").startswith("nucdeform contact-ellipsoid --a 1.8 --c 4.2")  # what made the file
    assert data == json.loads(capsys.readouterr().out)
    for key in (
        "energy_nucleus_fJ",
        "energy_actin_fJ",
        "actin_thickness_min_nm",
        "contact_extent_nucleus_z_min_um",
        "contact_extent_actin_z_max_um",
    ):
        assert np.isfinite(data[key]), key
    assert 0 < data["actin_thickness_min_nm"] < 750


def test_contact_ellipsoid_outside_the_tube_is_refused(capsys):
    assert main(["contact-ellipsoid", "--a", "0.8", "--c", "4.0"]) == 2
    assert "--a" in capsys.readouterr().err


def test_validate_config_says_which_settings_the_method_uses(tmp_path, capsys):
    config = tmp_path / "cell.toml"
    config.write_text(
        'method = "coupled"\n[actin]\ninner_radius_um = 1.5\n[segregated]\nequatorial_semiaxis_min_um = 1.2\n'
    )
    assert main(["validate-config", str(config)]) == 0
    out = capsys.readouterr().out
    assert "valid for method = coupled" in out and "[mesh]" in out and "not used" in out and "[segregated]" in out
    config.write_text(config.read_text().replace('"coupled"', '"segregated"'))
    assert main(["validate-config", str(config)]) == 2
    assert "segregated.equatorial_semiaxis_min_um" in capsys.readouterr().err


def test_check_mesh_writes_and_shows_the_discretisation_error(tmp_path, capsys):
    out = tmp_path / "checked"
    assert main(["solve", "--set", "mesh.size_um=0.6", "--check-mesh", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "mesh error" in printed
    check = json.loads((out / "result.json").read_text())["discretisation_error"]
    assert check["refined_mesh_size_um"] == 0.3 and check["refined_converged"] is True
    change = check["relative_change"]
    # halving the mesh moves c/a and the wall by well under a percent (README: mesh convergence)
    assert 0 < change["aspect_ratio"] < 1e-2 and 0 < change["actin_thickness_at_contact_nm"] < 2e-2
    assert "base_reaction_nN" not in change
    assert main(["solve", "--set", "method=segregated", "--check-mesh", "--out", str(out)]) == 2


def test_path_command_writes_the_table_the_summary_and_the_figures(tmp_path):
    code = main(["path", "--out", str(tmp_path), "--set", "mesh.size_um=0.6", "--set", "path.step_um=0.7"])
    assert code == 0
    data = json.loads((tmp_path / "result.json").read_text())
    for key in (
        "f_max_nN",
        "z_at_f_max_um",
        "indirect_force_nN",
        "filament_count",
        "area_per_filament_nm2",
        "filament_density_per_nm2",
        "shell_2d_modulus_mN_per_m",
        "parameters",
        "versions",
        "solver",
    ):
        assert key in data, key
    assert data["shell_2d_modulus_mN_per_m"] == pytest.approx(6.0)
    rows = list(csv.DictReader(open(tmp_path / "path.csv")))
    assert len(rows) == data["solver"]["positions"] >= 2
    assert {"z_nuc_um", "direct_force_nN", "holding_force_nN", "aspect_ratio"} <= set(rows[0])
    for name in ("force_vs_position.png", "pressure_profiles.png", "path.pvd"):
        assert (tmp_path / name).stat().st_size > 0
    assert "step_000" in (tmp_path / "path.pvd").read_text()
