"""Every command against hostile but realistic input: each case exits with the right status
(2 for bad input, 1 for a computation that found nothing), prints no traceback, and names
what is at fault (the parameter, the option, the file or the folder) in one error line.

The cases fail before anything is solved, so the whole suite runs in seconds."""

import json
import math
import re

import numpy as np
import pytest
import tifffile

from nucdeform.cli import main

# --set values that are wrong in type, sign, range or name; each must be refused by every
# command that reads parameters, naming the parameter
BAD_SETS = [
    ("nucleus.youngs_modulus_kPa", "-60"),
    ("nucleus.youngs_modulus_kPa", "nan"),
    ("nucleus.youngs_modulus_kPa", "inf"),
    ("nucleus.youngs_modulus_kPa", "sixty"),
    ("nucleus.youngs_modulus_kPa", "6e7"),
    ("nucleus.poisson_ratio", "0.5"),
    ("nucleus.poisson_ratio", "-1"),
    ("nucleus.outer_radius_um", "2800"),
    ("nucleus.inner_radius_um", "3.0"),
    ("nucleus.interior", "gel"),
    ("actin.thickness_um", "100"),
    ("actin.thickness_um", "0"),
    ("actin.length_um", "5"),
    ("actin.length_um", "1000"),
    ("actin.inner_radius_um", "3"),
    ("actin.poisson_ratio", "0.7"),
    ("mesh.size_um", "100"),
    ("mesh.size_um", "0.001"),
    ("mesh.nucleus_wall_elements", "0"),
    ("mesh.nucleus_wall_elements", "1.5"),
    ("contact.passes", "3"),
    ("contact.penetration_tolerance_nm", "1e6"),
    ("solver.max_newton_iterations", "0"),
    ("solver.state_cache", "maybe"),
    ("contact.formulation", "mortar"),
    ("contact.master_spline", "nurbs"),
    ("contact.points_per_edge", "1"),
    ("contact.points_per_edge", "11"),
    ("solver.assembly", "abaqus"),
    ("path.step_um", "100"),
    ("path.step_um", "-1"),
    ("path.direction", "sideways"),
    ("kinetics.filament_density_per_nm2", "1e6"),
    ("kinetics.free_velocity_um_per_s", "1e3"),
    ("kinetics.law", "magic"),
    ("method", "fast"),
    ("nucleus.colour", "1"),
]
COMMANDS = {
    "solve": ["solve"],
    "path": ["path"],
    "kinetics": ["kinetics"],
    "show-config": ["show-config"],
    "sweep": ["sweep", "--grid", "nucleus.youngs_modulus_kPa=50,60"],
    "fit": ["fit", "--aspect-ratio", "2.0", "--aspect-ratio-sd", "0.2"],
}


def run(argv, capsys):
    """The exit status and what went to stderr; argparse's own usage errors exit via SystemExit."""
    try:
        code = main(argv)
    except SystemExit as exit_:
        code = exit_.code
    captured = capsys.readouterr()
    return code, captured.err


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("name, value", BAD_SETS, ids=[f"{n}={v}" for n, v in BAD_SETS])
def test_a_bad_parameter_is_refused_by_every_command_naming_it(command, name, value, tmp_path, capsys):
    out = [] if command == "show-config" else ["--out", str(tmp_path / "out")]
    code, err = run(COMMANDS[command] + ["--set", f"{name}={value}"] + out, capsys)
    assert code == 2, err
    assert "Traceback" not in err and err.startswith("error: ") and err.count("\n") == 1
    assert name in err
    assert not (tmp_path / "out").exists()  # refused before anything was written


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Hostile files and folders, made once (a folder named 'handmade': the strict-JSON check
    of the suite leaves its malformed JSON alone)."""
    root = tmp_path_factory.mktemp("handmade")
    f = {"root": root}
    (root / "afile").write_text("x")
    f["afile"] = root / "afile"
    f["below_file"] = root / "afile" / "out"
    (root / "folder").mkdir()
    f["folder"] = root / "folder"
    texts = {
        "not_utf8.toml": b"[nucleus]\nyoungs_modulus_kPa = 60 # \xff\xfe\n",
        "binary.toml": b"\x00\x01\x02\x03TOML?",
        "duplicate.toml": b"[nucleus]\nyoungs_modulus_kPa = 60\nyoungs_modulus_kPa = 50\n",
        "broken.toml": b"[nucleus\n",
        "unknown.toml": b"[bead]\nradius_um = 2\n",
        "bad_value.toml": b"[nucleus]\nyoungs_modulus_kPa = -5\n",
        "string_value.toml": b'[mesh]\nsize_um = "fine"\n',
    }
    for name, data in texts.items():
        (root / name).write_bytes(data)
        f[name] = root / name
    # images
    rng = np.random.default_rng(1)
    field = rng.uniform(0, 100, (64, 64)).astype(np.float32)
    for name, data in {
        "nan.tif": np.where(np.arange(64 * 64).reshape(64, 64) % 97 == 0, np.nan, field).astype(np.float32),
        "inf.tif": np.where(field > 99.9, np.inf, field).astype(np.float32),
        "constant.tif": np.full((64, 64), 7, np.uint16),
        "zeros.tif": np.zeros((64, 64), np.uint16),
        "tiny.tif": np.ones((1, 1), np.uint16),
        "good.tif": field,
    }.items():
        tifffile.imwrite(root / name, data)
        f[name] = root / name
    tifffile.imwrite(root / "stack.tif", rng.uniform(0, 100, (5, 32, 32)).astype(np.float32), metadata={"axes": "ZYX"})
    f["stack.tif"] = root / "stack.tif"
    (root / "junk.tif").write_text("not a tiff")
    f["junk.tif"] = root / "junk.tif"
    from nucdeform import Parameters

    params = Parameters().to_json_dict()
    solve = {"converged": True, "scenario": "full_engulfment", "message": "", "parameters": params,
             "quantities": {"aspect_ratio": 1.93}}  # fmt: skip
    records = {
        "solve_folder": solve,
        "aspect_abc": {**solve, "quantities": {"aspect_ratio": "abc"}},
        "aspect_negative": {**solve, "quantities": {"aspect_ratio": -5}},
        "converged_yes": {**solve, "converged": "yes"},
        "unknown_scenario": {**solve, "scenario": "bead_rolling"},
        "unknown_quantity": {**solve, "quantities": {"happiness": 1.0}},
        "bad_parameters": {**solve, "parameters": {"nucleus": {"youngs_modulus_kPa": -1}}},
        "path_no_rows": {"converged": True, "scenario": "engulfment_path", "direction": "push_in", "path": [],
                         "parameters": params},
        "path_strings": {"converged": True, "scenario": "engulfment_path", "direction": "push_in",
                         "parameters": params, "path": [{"z_nuc_um": 0.0, "direct_force_nN": "a lot",
                         "equatorial_semiaxis_um": 2.8, "polar_semiaxis_um": 2.8}] * 3},
        "path_pull_out": {"converged": True, "scenario": "engulfment_path", "direction": "pull_out",
                          "parameters": params, "path": [{"z_nuc_um": float(z), "direct_force_nN": 1.0,
                          "equatorial_semiaxis_um": 2.8, "polar_semiaxis_um": 2.8} for z in range(3)]},
    }  # fmt: skip
    # result folders that are not what they claim: malformed JSON, and valid JSON out of its schema
    texts = {
        "truncated": '{"converged": true, "scenario": "engu',
        "empty": "",
        "a_list": "[1, 2, 3]",
        "nan_json": '{"converged": true, "scenario": "full_engulfment", "quantities": {"aspect_ratio": NaN}}',
    }
    for name, text in {**texts, **{name: json.dumps(data) for name, data in records.items()}}.items():
        (root / name).mkdir()
        (root / name / "result.json").write_text(text)
        f[name] = root / name
    path = {"converged": True, "scenario": "engulfment_path", "direction": "push_in", "snaps": [],
            "parameters": params, "path": [{"z_nuc_um": float(z), "hold_z_um": float(z), "direct_force_nN": 1.0,
            "equatorial_semiaxis_um": 2.8, "polar_semiaxis_um": 2.8} for z in range(5)]}  # fmt: skip
    (root / "good_path").mkdir()
    (root / "good_path" / "result.json").write_text(json.dumps(path))
    f["good_path"] = root / "good_path"
    # movies for --fit-to
    for name, text in {
        "movie_no_columns.csv": "a,b\n1,2\n",
        "movie_strings.csv": "time_s,aspect_ratio\n0,1.5\n1,much\n2,1.7\n",
        "movie_empty.csv": "",
        "movie_short.csv": "time_s,aspect_ratio\n0,1.5\n",
        "movie_nan.csv": "time_s,aspect_ratio\n0,1.5\n1,nan\n2,1.7\n",
    }.items():
        (root / name).write_text(text)
        f[name] = root / name
    (root / "movie_binary.csv").write_bytes(b"\xff\xfe\x00\x01")
    f["movie_binary.csv"] = root / "movie_binary.csv"
    # a sweep at nu_s = 0.3 only, and one over another grid
    sweep = root / "sweep_nu03"
    sweep.mkdir()
    grids = [{"name": "nucleus.youngs_modulus_kPa", "values": [25.0, 50.0, 100.0, 200.0]}]
    (sweep / "sweep.json").write_text(
        json.dumps({"grids": grids, "base_parameters": params, "follow_path": False, "keys": []})
    )
    lines = ["nucleus.youngs_modulus_kPa,status,aspect_ratio,actin_thickness_at_contact_nm"]
    lines += [f"{E},converged,{4 - math.log(E / 25)},{600 - 50 * math.log(E / 25)}" for E in (25, 50, 100, 200)]
    (sweep / "sweep.csv").write_text("\n".join(lines) + "\n")
    f["sweep_nu03"] = sweep
    other = root / "other_sweep"
    other.mkdir()
    (other / "sweep.json").write_text(
        json.dumps(
            {
                "grids": [{"name": "nucleus.poisson_ratio", "values": [0.1, 0.2]}],
                "base_parameters": params,
                "follow_path": False,
                "keys": [],
            }
        )
    )
    f["other_sweep"] = other
    return f


# (id, argv with {placeholders} for the files above, the exit status, what the message must name)
CASES = [
    # configuration files
    *[
        (f"{command}-config-{name}", [command, *option, "{" + name + "}"], 2, name.split(".")[0])
        for command, option in (
            ("solve", ["--config"]),
            ("path", ["--config"]),
            ("show-config", ["--config"]),
            ("validate-config", []),
        )
        for name in (
            "not_utf8.toml",
            "binary.toml",
            "duplicate.toml",
            "broken.toml",
            "unknown.toml",
            "bad_value.toml",
            "string_value.toml",
            "folder",
            "missing.toml",
        )
    ],
    # output folders: an existing file, a folder below a file
    *[
        (f"{name}-out-{where}", argv + ["--out", "{" + where + "}"], 2, "afile")
        for name, argv in {
            "solve": ["solve"],
            "path": ["path"],
            "kinetics": ["kinetics", "--path-from", "{good_path}"],
            "sweep": ["sweep", "--grid", "nucleus.youngs_modulus_kPa=50,60"],
            "fit": ["fit", "--aspect-ratio", "2", "--aspect-ratio-sd", "0.2", "--from-sweep", "{sweep_nu03}"],
            "contact-ellipsoid": ["contact-ellipsoid", "--a", "1.8", "--c", "4.2"],
            "reproduce": ["reproduce", "--quick"],
            "measure-nuclei": ["measure", "nuclei", "{good.tif}", "--pixel-size-um", "0.1"],
            "measure-thickness": ["measure", "thickness", "{good.tif}", "--pixel-size-um", "0.1", "--line", "1,1,9,9"],
        }.items()
        for where in ("afile", "below_file")
    ],
    # kinetics --path-from and --fit-to
    *[
        (f"kinetics-path-from-{name}", ["kinetics", "--path-from", "{" + name + "}", "--out", "{root}/k"], 2, name)
        for name in (
            "missing_folder",
            "afile",
            "folder",
            "truncated",
            "empty",
            "nan_json",
            "a_list",
            "solve_folder",
            "path_no_rows",
            "path_strings",
            "path_pull_out",
            "unknown_scenario",
            "converged_yes",
            "bad_parameters",
        )
    ],
    (
        "kinetics-override-of-the-path",
        ["kinetics", "--path-from", "{good_path}", "--set", "nucleus.youngs_modulus_kPa=150", "--out", "{root}/k"],
        2,
        "nucleus.youngs_modulus_kPa",
    ),  # fmt: skip
    *[
        (
            f"kinetics-fit-to-{name}",
            ["kinetics", "--path-from", "{good_path}", "--fit-to", "{" + name + "}", "--out", "{root}/k"],
            2,
            name.split(".")[0],
        )
        for name in (
            "movie_no_columns.csv",
            "movie_strings.csv",
            "movie_empty.csv",
            "movie_short.csv",
            "movie_nan.csv",
            "movie_binary.csv",
            "folder",
            "missing.csv",
        )
    ],
    # fits
    (
        "fit-nu-not-in-the-sweep",
        [
            "fit",
            "--aspect-ratio",
            "2",
            "--aspect-ratio-sd",
            "0.2",
            "--poisson-ratio",
            "0.1",
            "--from-sweep",
            "{sweep_nu03}",
        ],
        2,
        "nucleus.poisson_ratio",
    ),  # fmt: skip
    (
        "fit-other-cell-than-the-sweep",
        [
            "fit",
            "--aspect-ratio",
            "2",
            "--aspect-ratio-sd",
            "0.2",
            "--set",
            "actin.youngs_modulus_kPa=20",
            "--from-sweep",
            "{sweep_nu03}",
        ],
        2,
        "actin.youngs_modulus_kPa",
    ),  # fmt: skip
    *[
        (
            f"fit-sd-{value}",
            ["fit", "--aspect-ratio", "2", "--aspect-ratio-sd", value, "--from-sweep", "{sweep_nu03}"],
            2,
            "--aspect-ratio-sd",
        )
        for value in ("nan", "0", "-0.1", "inf")
    ],
    *[
        (
            f"fit-aspect-{value}",
            ["fit", "--aspect-ratio", value, "--aspect-ratio-sd", "0.2", "--from-sweep", "{sweep_nu03}"],
            2,
            "c/a",
        )
        for value in ("nan", "0.5", "inf")
    ],
    (
        "fit-from-a-missing-sweep",
        ["fit", "--aspect-ratio", "2", "--aspect-ratio-sd", "0.2", "--from-sweep", "{root}/nowhere"],
        2,
        "nowhere",
    ),  # fmt: skip
    (
        "fit-from-a-solve-folder",
        ["fit", "--aspect-ratio", "2", "--aspect-ratio-sd", "0.2", "--from-sweep", "{solve_folder}"],
        2,
        "solve_folder",
    ),  # fmt: skip
    (
        "fit-bad-poisson-range",
        [
            "fit",
            "--aspect-ratio",
            "2",
            "--aspect-ratio-sd",
            "0.2",
            "--poisson-range",
            "0.4:0.1",
            "--from-sweep",
            "{sweep_nu03}",
        ],
        2,
        "--poisson-range",
    ),  # fmt: skip
    (
        "fit-min-above-max",
        ["fit", "--aspect-ratio", "2", "--aspect-ratio-sd", "0.2", "--min-kPa", "300"],
        2,
        "--min-kPa",
    ),
    # sweeps
    *[
        (
            f"sweep-workers-{n}",
            ["sweep", "--grid", "nucleus.youngs_modulus_kPa=50,60", "--workers", n, "--out", "{root}/s"],
            2,
            "--workers",
        )
        for n in ("0", "-2")
    ],
    (
        "sweep-into-another-sweep",
        ["sweep", "--grid", "nucleus.youngs_modulus_kPa=50,60", "--out", "{other_sweep}"],
        2,
        "the grids",
    ),
    *[
        (f"sweep-grid-{spec}", ["sweep", "--grid", spec, "--out", "{root}/s"], 2, spec.split("=")[0])
        for spec in (
            "nucleus.youngs_modulus_kPa",
            "nucleus.youngs_modulus_kPa=",
            "nucleus.youngs_modulus_kPa=1:2",
            "nucleus.youngs_modulus_kPa=10:20:0",
            "nucleus.youngs_modulus_kPa=a:b:3",
            "nucleus.youngs_modulus_kPa=50,,60",
            "nucleus.youngs_modulus_kPa=-5,60",
            "bead.radius_um=1,2",
        )
    ],  # fmt: skip
    ("sweep-no-grid", ["sweep", "--out", "{root}/s"], 2, "--grid"),
    ("reproduce-workers-0", ["reproduce", "--workers", "0", "--out", "{root}/r"], 2, "--workers"),
    # contact-ellipsoid
    *[
        (f"contact-ellipsoid-{a}-{c}", ["contact-ellipsoid", "--a", a, "--c", c], 2, name)
        for a, c, name in (
            ("0.5", "4.2", "--a"),
            ("3.5", "4.2", "--a"),
            ("1.8", "1.0", "--c"),
            ("1.8", "7", "--c"),
            ("nan", "4.2", "--a"),
            ("1.8", "nan", "--c"),
        )
    ],  # fmt: skip
    # images
    *[
        (
            f"measure-nuclei-{name}",
            ["measure", "nuclei", "{" + name + "}", "--pixel-size-um", "0.1", "--out", "{root}/m"],
            2,
            name,
        )
        for name in ("nan.tif", "inf.tif", "constant.tif", "zeros.tif", "tiny.tif", "junk.tif", "missing.tif")
    ],
    *[
        (
            f"measure-nuclei-pixel-{value}",
            ["measure", "nuclei", "{good.tif}", "--pixel-size-um", value, "--out", "{root}/m"],
            2,
            "pixel_size_um",
        )
        for value in ("0", "nan", "-0.1", "inf")
    ],
    *[
        (
            f"measure-nuclei-z-step-{value}",
            ["measure", "nuclei", "{stack.tif}", "--pixel-size-um", "0.1", "--z-step-um", value, "--out", "{root}/m"],
            2,
            "z_step_um",
        )
        for value in ("0", "nan", "-1")
    ],
    ("measure-nuclei-no-image", ["measure", "nuclei", "--out", "{root}/m"], 2, "no image"),
    (
        "measure-nuclei-glob-matches-nothing",
        ["measure", "nuclei", "{root}/*.nothing", "--out", "{root}/m"],
        2,
        "*.nothing",
    ),
    (
        "measure-nuclei-psf",
        ["measure", "nuclei", "{good.tif}", "--psf-sigma-um", "-1", "--out", "{root}/m"],
        2,
        "--psf-sigma-um",
    ),
    (
        "measure-nuclei-labels-count",
        ["measure", "nuclei", "{good.tif}", "--labels", "{good.tif}", "--labels", "{good.tif}", "--out", "{root}/m"],
        2,
        "--labels",
    ),  # fmt: skip
    *[
        (
            f"measure-thickness-{name}",
            [
                "measure",
                "thickness",
                "{" + name + "}",
                "--pixel-size-um",
                "0.1",
                "--line",
                "1,1,9,9",
                "--out",
                "{root}/t",
            ],
            2,
            name,
        )
        for name in ("nan.tif", "constant.tif", "tiny.tif", "junk.tif", "missing.tif")
    ],
    (
        "measure-thickness-bad-line",
        ["measure", "thickness", "{good.tif}", "--pixel-size-um", "0.1", "--line", "1,2,3", "--out", "{root}/t"],
        2,
        "--line",
    ),  # fmt: skip
    (
        "measure-thickness-pixel-0",
        ["measure", "thickness", "{good.tif}", "--pixel-size-um", "0", "--line", "1,1,9,9", "--out", "{root}/t"],
        2,
        "pixel_size_um",
    ),  # fmt: skip
    # the rest
    ("verify-unknown-case", ["verify", "--case", "no_such_case"], 2, "no_such_case"),
    ("set-without-equals", ["solve", "--set", "nucleus.youngs_modulus_kPa"], 2, "--set"),
    ("unknown-command", ["dance"], 2, "dance"),
    ("fit-without-data", ["fit"], 2, "--aspect-ratio"),
]


@pytest.mark.parametrize("argv, status, named", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_hostile_input_gets_one_clear_line_and_its_exit_status(argv, status, named, files, capsys):
    values = {k: str(v) for k, v in files.items()}
    values |= {name: str(files["root"] / name) for name in ("missing_folder", "missing.toml", "missing.csv",
                                                            "missing.tif")}  # fmt: skip
    argv = [re.sub(r"\{([^{}]+)\}", lambda m: values[m.group(1)], a) for a in argv]
    code, err = run(argv, capsys)
    assert code == status, err
    assert "Traceback" not in err
    assert named in err, err


def test_the_suite_holds_at_least_150_cases():
    assert len(CASES) + len(BAD_SETS) * len(COMMANDS) >= 150
