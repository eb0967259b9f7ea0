"""The verification suite (``nucdeform verify``): every case within its bounds, and the
command's report and exit status."""

import math

import pytest

from nucdeform.cli import main
from nucdeform.verification import pressurised_sphere, suite
from nucdeform.verification.radial import fluid_filled_sphere


@pytest.mark.parametrize("case", list(suite.CASES))
def test_case_within_its_bounds(case):
    checks = list(suite.CASES[case]())
    assert checks, "a case that checks nothing"
    failed = [c for c in checks if not c.passed]
    assert not failed, failed


def test_an_incompressible_interior_carries_more_than_the_outer_pressure():
    # the compressible wall is squeezed while the cavity keeps its radius: the fluid
    # carries more than p_outer (equal only for an incompressible shell)
    sphere = pressurised_sphere(1.0, 1.75, 10.0, 0.4, outer_pressure_kPa=2.0, interior="fluid", size_um=0.3,
                                wall_elements=4)  # fmt: skip
    assert sphere.converged, sphere.message
    assert sphere.interior_pressure_kPa > 2.0 * 1.05
    assert abs(sphere.inner_radius_um - 1.0) < 1e-6  # the nodes of a cavity of the same volume
    assert sphere.outer_radius_um < 1.75
    # and the more compressible the shell, the more the fluid carries
    stiff_bulk = fluid_filled_sphere(1.0, 1.75, 10.0, 0.45, math.inf, 2.0).inner_pressure_kPa
    soft_bulk = fluid_filled_sphere(1.0, 1.75, 10.0, 0.2, math.inf, 2.0).inner_pressure_kPa
    assert 2.0 < stiff_bulk < soft_bulk


def test_a_filled_sphere_refuses_an_inner_pressure_and_a_core_without_its_law():
    with pytest.raises(ValueError, match="inner_pressure_kPa"):
        pressurised_sphere(1.0, 1.75, 10.0, 0.4, inner_pressure_kPa=1.0, interior="fluid")
    with pytest.raises(ValueError, match="core_youngs_modulus_kPa"):
        pressurised_sphere(1.0, 1.75, 10.0, 0.4, outer_pressure_kPa=1.0, interior="solid")
    with pytest.raises(ValueError, match="interior = 'gel'"):
        pressurised_sphere(1.0, 1.75, 10.0, 0.4, interior="gel")


def test_verify_prints_each_error_beside_its_bound(capsys):
    assert main(["verify", "--case", "volume_derivatives"]) == 0
    out = capsys.readouterr().out
    assert "error" in out and "bound" in out
    assert "4 of 4 checks within their bounds" in out
    assert out.count(" ok") == 4


def test_verify_fails_when_a_check_exceeds_its_bound(capsys, monkeypatch):
    def tight():
        yield suite.Check("made up", "an error", 1e-3, 1e-6)

    from nucdeform.orchestration.verification import VERIFICATION_CASES

    monkeypatch.setitem(VERIFICATION_CASES, "made_up", tight)
    assert main(["verify", "--case", "made_up"]) == 1
    assert "FAILED" in capsys.readouterr().out
    assert main(["verify", "--case", "no_such_case"]) == 2
