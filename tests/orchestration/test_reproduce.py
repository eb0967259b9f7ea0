"""nucdeform reproduce --quick: the figures and the report, with numbers next to the paper's."""

import csv
import json

import pytest

from nucdeform.cli import main
from nucdeform.orchestration.reproduce import report_table

FIGURES = (
    "fig4_shapes.png",
    "fig5_semiaxes.png",
    "fig6A_revolved.png",
    "figS6_energy_curves.png",
    "figS7A_pressure_profiles.png",
    "figS7B_force.png",
    "figS8_force.png",
    "report.md",
)


@pytest.mark.slow
def test_quick_reproduce_writes_the_figures_and_the_report_from_result_files(tmp_path):
    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--workers", "2"]) == 0
    for name in FIGURES:
        assert (tmp_path / name).stat().st_size > 0, name
    report = json.loads((tmp_path / "report.json").read_text())
    best = report["best-fit E_s (c/a = 2, nu_s = 0.3)"]["coupled"]
    assert 40 < float(best.split()[0]) < 80  # kPa, the paper's ~60
    assert float(report["a at E_s = 50 kPa, nu_s = 0.1 (segregated)"]["segregated"].split()[0]) == pytest.approx(
        1.72, abs=0.05
    )
    # the numbers are the result files' numbers
    e60 = json.loads((tmp_path / "fig4" / "E60" / "result.json").read_text())["quantities"]
    assert report["c/a at E_s = 60 kPa, nu_s = 0.3"]["coupled"] == f"{e60['aspect_ratio']:.3f}"
    rows = {
        float(r["nucleus.youngs_modulus_kPa"]): r for r in csv.DictReader(open(tmp_path / "figS8_sweep" / "sweep.csv"))
    }
    f_max = float(rows[60.0]["f_max_nN"])
    assert report["f_max along the engulfment path, E_s = 60 kPa"]["coupled"].startswith(f"{f_max:.2f} nN")
    assert f_max > float(e60["indirect_force_nN"])  # the path's maximum exceeds the paper's estimator
    fit = json.loads((tmp_path / "fit.json").read_text())
    assert report["2D modulus of the shell, E_s h"]["coupled"].startswith(f"{fit['youngs_modulus_kPa'] * 0.1:.1f}")
    # and change when the files change
    fit["youngs_modulus_kPa"] = 123.4
    (tmp_path / "fit.json").write_text(json.dumps(fit))
    assert report_table(tmp_path)["best-fit E_s (c/a = 2, nu_s = 0.3)"][0].startswith("123.4 kPa")
