"""The Python API: nucdeform.solve and friends, the Result object, its fields, plots and files."""

import pytest

import nucdeform
from nucdeform import ParameterError, Parameters
from nucdeform.model.quantities import QUANTITIES, Quantities, UnknownQuantityError

COARSE = {"mesh.size_um": 0.6}


@pytest.fixture(scope="module")
def coarse_result():
    result = nucdeform.solve(overrides=COARSE)
    assert result.converged, result.message  # no test below may pass on an unconverged solve
    return result


def test_solve_takes_keyword_overrides_with_double_underscores_for_dots():
    from nucdeform.api import parameters_with

    params = parameters_with(None, None, nucleus__youngs_modulus_kPa=50, mesh__size_um=0.6)
    assert params.nucleus.youngs_modulus_kPa == 50.0 and params.mesh.size_um == 0.6
    with pytest.raises(ParameterError, match="nucleus.youngs_modulus_kPa"):
        nucdeform.solve(nucleus__youngs_modulus_kPa=-1)
    with pytest.raises(ParameterError, match="nucleus.shell_thickness"):
        nucdeform.solve(nucleus__shell_thickness=0.1)
    # a mapping where the Parameters go is a set of overrides on the defaults, not a crash
    from_mapping = parameters_with({"mesh.size_um": 0.6}, None, nucleus__youngs_modulus_kPa=50)
    assert from_mapping == params
    with pytest.raises(nucdeform.ParameterTypeError, match="parameters must be Parameters"):
        parameters_with("cell.toml")


def test_the_api_and_the_run_function_give_the_same_quantities(coarse_result):
    from nucdeform.orchestration.engulfment import run_full_engulfment

    direct = run_full_engulfment(Parameters().with_values(COARSE))
    assert coarse_result.converged and direct.converged
    for name, value in direct.quantities.items():
        assert coarse_result.quantities[name] == pytest.approx(value, rel=1e-9, abs=1e-12)


def test_quantities_are_attributes_with_units_and_refuse_unknown_names(coarse_result):
    q = coarse_result.quantities
    assert isinstance(q, Quantities)
    assert q.aspect_ratio == q["aspect_ratio"] == pytest.approx(q.polar_semiaxis_um / q.equatorial_semiaxis_um)
    assert q.unit("energy_total_fJ") == "fJ" and "strain energy" in q.description("energy_nucleus_fJ")
    with pytest.raises(AttributeError, match="not a quantity"):
        _ = q.aspect_ration
    with pytest.raises(UnknownQuantityError, match="aspect_ratio"):
        Quantities({"aspect_ration": 1.0})
    with pytest.raises(AttributeError, match="read-only"):
        q.aspect_ratio = 2.0


@pytest.mark.parametrize("name", sorted(QUANTITIES))
def test_every_quantity_name_ends_with_its_unit(name):
    unit = QUANTITIES[name].unit
    suffix = {"um": "_um", "nm": "_nm", "nN": "_nN", "fJ": "_fJ", "kPa": "_kPa", "um2": "_um2", "nm2": "_nm2",
              "1/nm2": "_per_nm2", "mN/m": "_mN_per_m", "s": "_s", "um/s": "_um_per_s"}  # fmt: skip
    if unit:
        assert name.endswith(suffix[unit]), (name, unit)
    else:  # a ratio or a count carries no unit suffix
        assert not any(name.endswith(s) for s in suffix.values()), name


def test_an_unconverged_solve_has_no_quantities_and_no_fields():
    starved = {"solver.max_newton_iterations": 1, "solver.initial_steps": 1, "solver.min_step_fraction": 0.25,
               "solver.relaxation_iterations": 0}  # fmt: skip
    result = nucdeform.solve(overrides={**COARSE, **starved})
    assert not result.converged and len(result.quantities) == 0
    with pytest.raises(RuntimeError, match="no state"):
        result.fields("nucleus")


def test_sweep_refuses_a_bad_grid_before_any_solve(tmp_path):
    with pytest.raises(ParameterError, match="nucleus.youngs_modulus_kPa"):
        nucdeform.sweep({"nucleus.youngs_modulus_kPa": [-5.0, 60.0]}, tmp_path)
    assert not any(tmp_path.iterdir())


def test_every_table_and_csv_column_names_a_registered_quantity():
    from nucdeform.model import quantities

    for names in (quantities.FULL_ENGULFMENT_TABLE, quantities.SEGREGATED_TABLE, quantities.SWEEP_COLUMNS,
                  quantities.PATH_SUMMARY, quantities.PATH_COLUMNS):  # fmt: skip
        assert set(names) <= set(QUANTITIES), set(names) - set(QUANTITIES)


def test_measure_nuclei_reads_segments_and_removes_the_psf(tmp_path):
    # an ellipsoid of c/a 1.8 under an axial blur 3x the lateral, written as an ImageJ stack
    import tifffile

    from nucdeform.imaging.synthetic import ellipsoid_stack

    image, true = ellipsoid_stack(1.8, seed=3)
    file = tmp_path / "stack.tif"
    tifffile.imwrite(file, image.data.astype("uint16"), imagej=True, resolution=(10.0, 10.0),
                     metadata={"unit": "um", "spacing": image.z_step_um, "axes": "ZYX"})  # fmt: skip
    (row,) = nucdeform.measure_nuclei(file, psf_sigma_um=(0.6, 0.2, 0.2), smoothing_um=0.2)
    assert row["aspect_ratio"] == pytest.approx(true[0] / true[1], rel=0.02)
    assert row["semiaxes_from"] == "light, PSF removed"
    (plain,) = nucdeform.measure_nuclei(file, smoothing_um=0.2)
    assert plain["semiaxes_from"] == "mask"


def test_an_assay_is_named_and_runs_as_its_command_does():
    with pytest.raises(ParameterError, match="'squeeze'.*indentation"):
        nucdeform.assay("squeeze")
    with pytest.raises(ParameterError, match="pipette.inner_radius_um"):  # validated before any mesh
        nucdeform.assay("aspiration", pipette__inner_radius_um=-1.0)
    settings = {"mesh.size_um": 0.6, "mesh.pole_size_um": 0.04, "indenter.points": 2, "indenter.max_depth_um": 0.2}
    curve = nucdeform.assay("indentation", overrides=settings)
    from nucdeform.orchestration.indentation import run_indentation

    direct = run_indentation(Parameters().with_values(settings))
    assert curve.completed and curve.column("force_nN") == pytest.approx(direct.column("force_nN"), rel=1e-12)
