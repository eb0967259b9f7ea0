"""nucdeform reproduce --quick: the figures and the report, with numbers next to the paper's."""
import json

import pytest

from nucdeform.cli import main


@pytest.mark.slow
def test_quick_reproduce_writes_the_figures_and_the_report(tmp_path):
    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--workers", "2"]) == 0
    for name in ("fig4_shapes.png", "fig5_semiaxes.png", "figS6_energy_curves.png", "report.md"):
        assert (tmp_path / name).stat().st_size > 0
    report = json.loads((tmp_path / "report.json").read_text())
    best = report["best-fit E_s (c/a = 2, nu_s = 0.3)"]["coupled"]
    assert 40 < float(best.split()[0]) < 80  # kPa, the paper's ~60
    assert report["2D modulus of the shell, E_s h"]["coupled"] == "6.0 mN/m"
    assert float(report["a at E_s = 50 kPa, nu_s = 0.1 (segregated)"]["segregated"].split()[0]) == pytest.approx(
        1.72, abs=0.05)
    assert "not computed" in (tmp_path / "report.md").read_text()
