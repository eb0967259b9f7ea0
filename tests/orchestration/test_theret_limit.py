"""Theret's half-space law reached by the finite elements (``nucdeform verify --case
theret_limit``)."""

import pytest

from nucdeform.orchestration.theret_limit import theret_limit
from nucdeform.orchestration.verification import VERIFICATION_CASES, run_verification
from nucdeform.validation import ParameterError


def test_the_fe_case_is_one_of_verify_s():
    assert VERIFICATION_CASES["theret_limit"] is theret_limit
    with pytest.raises(ParameterError, match="theret_limit"):  # named among the cases an unknown one is refused with
        run_verification(["no_such_case"])


@pytest.mark.slow
def test_the_fe_sphere_s_slope_falls_to_within_5_percent_of_theret_s():
    """R / R_p = 20, 40, 80 with the lip R_p / 50 (about 4 min): measured 1.08, 1.035, 1.014
    x Theret's slope; the tongue within 1.3-3.2 % of the boundary-integral reference."""
    checks = list(theret_limit())
    assert len(checks) == 5
    failed = [c for c in checks if not c.passed]
    assert not failed, failed
