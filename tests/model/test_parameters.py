"""Parameters: defaults from MODEL.md, validation at construction, TOML round trip."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from nucdeform.mechanics.materials import lame_parameters
from nucdeform.model.parameters import (
    Actin,
    MeshSettings,
    Nucleus,
    ParameterError,
    Parameters,
    ParameterTypeError,
    load_parameters,
)
from nucdeform.validation import InputFileError


def test_defaults_are_the_papers_geometry_and_best_fit():
    p = Parameters()
    assert (p.nucleus.inner_radius_um, p.nucleus.outer_radius_um) == (2.7, 2.8)
    assert (p.nucleus.youngs_modulus_kPa, p.nucleus.poisson_ratio) == (60.0, 0.3)
    assert (p.actin.inner_radius_um, p.actin.thickness_um, p.actin.length_um) == (1.0, 0.75, 12.0)
    assert (p.actin.youngs_modulus_kPa, p.actin.poisson_ratio) == (10.0, 0.4)
    assert p.method == "coupled"
    assert p.actin.base_area_um2 == pytest.approx(math.pi * (1.75**2 - 1.0), rel=1e-12)


def test_lame_parameters():
    mu, lam = lame_parameters(10.0, 0.4)
    assert mu == pytest.approx(10 / 2.8)
    assert lam == pytest.approx(10 * 0.4 / (1.4 * 0.2))


@pytest.mark.parametrize(
    "name, value, fragment",
    [
        ("nucleus.inner_radius_um", -1.0, "> 0"),
        ("nucleus.inner_radius_um", 2.9, "smaller than"),
        ("nucleus.youngs_modulus_kPa", 0.0, "> 0"),
        ("nucleus.poisson_ratio", 0.5, "(-1, 0.5)"),
        ("actin.poisson_ratio", -1.0, "(-1, 0.5)"),
        ("actin.length_um", 5.0, "too short"),
        ("actin.thickness_um", 0.0, "> 0"),
        ("actin.inner_radius_um", 3.0, "smaller than"),
        ("method", "exact", "one of"),
        ("mesh.nucleus_wall_elements", 0, ">= 1"),
        ("mesh.size_um", 100.0, "too coarse"),
        ("mesh.size_um", 0.001, "degrees of freedom"),
        ("mesh.max_dofs", 0, ">= 1"),
        ("contact.passes", 3, "1 or 2"),
        ("solver.relaxation_iterations", -1, ">= 0"),
        ("solver.relaxation_step", 0.5, "[0.0, 0.1]"),
        ("segregated.equatorial_semiaxis_min_um", -1.0, "> 0"),
    ],
)
def test_bad_values_name_parameter_value_and_range(name, value, fragment):
    with pytest.raises(ParameterError) as error:
        Parameters().with_values({name: value})
    message = str(error.value)
    assert name in message and fragment in message


def test_non_numbers_are_type_errors():
    with pytest.raises(ParameterTypeError, match="nucleus.youngs_modulus_kPa"):
        Nucleus(youngs_modulus_kPa="sixty")
    with pytest.raises(ParameterTypeError, match="must be a number"):
        Parameters().with_values({"actin.length_um": "long"})
    with pytest.raises(ParameterTypeError):
        Actin(poisson_ratio=True)


def test_unknown_parameter_lists_the_known_ones():
    with pytest.raises(ParameterError, match="nucleus.poisson_ratio"):
        Parameters().with_values({"nucleus.poison_ratio": 0.3})


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_poisson_ratio_outside_open_interval_always_rejected(nu):
    if -1.0 < nu < 0.5:
        assert Nucleus(poisson_ratio=nu).poisson_ratio == nu
    else:
        with pytest.raises(ParameterError):
            Nucleus(poisson_ratio=nu)


def test_strings_from_the_command_line_are_parsed_to_the_field_type():
    p = Parameters().with_values(
        {"nucleus.youngs_modulus_kPa": "50", "mesh.actin_wall_elements": "6", "method": "segregated"}
    )
    assert p.nucleus.youngs_modulus_kPa == 50.0
    assert p.mesh.actin_wall_elements == 6 and isinstance(p.mesh.actin_wall_elements, int)
    assert p.method == "segregated"


def test_toml_round_trip(tmp_path):
    p = Parameters().with_values({"nucleus.youngs_modulus_kPa": 25.5, "actin.length_um": 14.0, "mesh.size_um": 0.1})
    path = p.save_toml(tmp_path / "run.toml")
    assert load_parameters(path) == p


def test_partial_toml_and_overrides(tmp_path):
    path = tmp_path / "partial.toml"
    path.write_text("[nucleus]\nyoungs_modulus_kPa = 100\n")
    p = load_parameters(path, {"nucleus.poisson_ratio": "0.1"})
    assert p.nucleus.youngs_modulus_kPa == 100.0 and p.nucleus.poisson_ratio == 0.1
    assert p.actin == Actin()


def test_bad_toml_files_are_clear_errors(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        load_parameters(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[nucleus\n")
    with pytest.raises(InputFileError, match="not valid TOML"):
        load_parameters(bad)
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[bead]\nradius_um = 2\n")
    with pytest.raises(ParameterError, match="unknown section"):
        load_parameters(unknown)


def test_mesh_settings_validation():
    with pytest.raises(ParameterError, match="mesh.size_um"):
        MeshSettings(size_um=-0.1)
    with pytest.raises(ParameterTypeError, match="integer"):
        MeshSettings(actin_wall_elements=2.5)


def test_every_parameter_states_its_range_in_show_config():
    from nucdeform.model.parameters import LIMITS, SECTION_RANGES, allowed

    assert set(LIMITS) | set(SECTION_RANGES) == set(Parameters.names()) and not set(LIMITS) & set(SECTION_RANGES)
    text = Parameters().to_toml(ranges=True)
    for name in Parameters.names():
        assert allowed(name) and allowed(name) in text, name


@pytest.mark.parametrize(
    "name, limit_value, beyond",
    [
        ("path.step_um", 0.7, 0.71),  # R_n / 4 for the paper's R_n = 2.8 um
        ("actin.thickness_um", 2.8, 2.81),  # R_n
        ("actin.length_um", 70.0, 70.1),  # 25 R_n
        ("kinetics.filament_density_per_nm2", 0.03, 0.031),  # close packing
        ("kinetics.free_velocity_um_per_s", 10.0, 10.5),
        ("nucleus.youngs_modulus_kPa", 1e6, 1.1e6),
        ("contact.penetration_tolerance_nm", 7.5, 7.6),  # 1 % of the 0.75 um wall
    ],
)
def test_a_physical_range_admits_its_bound_and_refuses_beyond_it_naming_the_parameter(name, limit_value, beyond):
    assert Parameters().with_values({name: limit_value}).get(name) == limit_value
    with pytest.raises(ParameterError, match=name):
        Parameters().with_values({name: beyond})


def test_a_relative_range_follows_the_nucleus():
    big = Parameters().with_values({"nucleus.inner_radius_um": 5.9, "nucleus.outer_radius_um": 6.0,
                                    "actin.length_um": 25.0, "path.step_um": 1.5})  # fmt: skip
    assert big.path.step_um == 1.5  # 6 um / 4 = 1.5 um: allowed for this nucleus, not for the paper's
    with pytest.raises(ParameterError, match="path.step_um"):
        Parameters().with_values({"path.step_um": 1.5})


def test_each_output_s_columns_are_the_quantities_tagged_for_it():
    from nucdeform.model.quantities import KINETICS_COLUMNS, QUANTITIES, SIGNED, Quantity, tagged

    # a curve's table starts with what it is a curve of, then what drives it
    assert KINETICS_COLUMNS[:4] == ("time_s", "position_um", "force_nN", "velocity_um_per_s")
    assert tagged("path_column")[:2] == ("z_nuc_um", "hold_z_um")
    # every tag in use names an output or a property, and each such set is the tag's
    assert SIGNED == {name for name, q in QUANTITIES.items() if "signed" in q.tags}
    with pytest.raises(ValueError, match="unknown tags"):
        Quantity("x_um", "um", "x", "a position", tags=("sweep_colum",))


def test_a_penetration_tolerance_below_the_penalty_s_rounding_is_refused_by_name():
    # the rounded ramp loads a point up to a gap of +smoothing: such a tolerance is never met
    with pytest.raises(ParameterError, match=r"contact\.penetration_tolerance_nm = 0\.001.*contact\.smoothing_um"):
        Parameters().with_values({"contact.penetration_tolerance_nm": 0.001})
    Parameters().with_values({"contact.penetration_tolerance_nm": 0.001, "contact.smoothing_um": 1e-6})
