"""Files and folders: strict JSON, atomic result folders, result files validated on load,
and the parsers of TOML files and --set values under arbitrary input (hypothesis)."""

import json
import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nucdeform
from nucdeform.cli import _overrides
from nucdeform.io import files
from nucdeform.io.files import read_json, staged_folder, strict_json_data, write_json
from nucdeform.model.parameters import Parameters, load_parameters
from nucdeform.orchestration.results import SavedResult
from nucdeform.validation import NucdeformError, OutputFolderError, ResultFileError

STRICT = dict(parse_constant=lambda name: (_ for _ in ()).throw(ValueError(f"{name} in strict JSON")))


def test_non_finite_numbers_are_written_as_null_with_where_and_what_they_were(tmp_path):
    data = {"quantities": {"a_um": math.nan, "b_um": 1.5}, "curve": [1.0, math.inf, -math.inf]}
    write_json(tmp_path / "x.json", data)
    back = json.loads((tmp_path / "x.json").read_text(), **STRICT)
    assert back["quantities"] == {"a_um": None, "b_um": 1.5} and back["curve"] == [1.0, None, None]
    assert back["null_values"]["quantities.a_um"].startswith("nan")
    assert back["null_values"]["curve[1]"].startswith("inf") and back["null_values"]["curve[2]"].startswith("-inf")


@given(
    st.recursive(
        st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=4), inner, max_size=4),
        max_leaves=20,
    )
)
def test_strict_json_data_always_serialises_strictly(data):
    cleaned, nulls = strict_json_data(data)
    text = json.dumps(cleaned, allow_nan=False)  # raises on any NaN or infinity left
    assert json.loads(text, **STRICT) == cleaned
    assert all(v.split(":")[0] in ("nan", "inf", "-inf") for v in nulls.values())


def test_read_json_names_the_file_of_a_truncated_empty_or_nan_result(tmp_path):
    tmp_path = tmp_path / "handmade"  # malformed on purpose: not for the suite's strict-JSON check
    tmp_path.mkdir()
    for name, text in (("truncated", '{"a": 1'), ("empty", ""), ("nan", '{"a": NaN}'), ("binary", None)):
        file = tmp_path / f"{name}.json"
        file.write_bytes(b"\xff\xfe\x00" if text is None else text.encode())
        with pytest.raises(ResultFileError, match=name):
            read_json(file)
    with pytest.raises(ResultFileError, match="does not exist"):
        read_json(tmp_path / "missing.json")


def test_a_staged_folder_appears_whole_or_not_at_all(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(RuntimeError):
        with staged_folder(target) as staging:
            (staging / "result.json").write_text("{}")
            raise RuntimeError("killed mid-write")
    assert not target.exists() and not list(tmp_path.glob(".out.partial-*"))
    with staged_folder(target) as staging:
        (staging / "result.json").write_text('{"run": 1}')
        (staging / "nucleus.vtu").write_text("one")
    assert json.loads((target / "result.json").read_text()) == {"run": 1}


def test_a_fault_while_moving_the_files_leaves_no_marker_of_a_mixed_folder(tmp_path, monkeypatch):
    target = tmp_path / "out"
    with staged_folder(target) as staging:
        (staging / "result.json").write_text('{"run": 1}')
        (staging / "nucleus.vtu").write_text("one")
    real_replace, moved = os.replace, []

    def replace_then_die(source, destination):
        if moved:  # the second move of the new run dies: the first file is already new
            raise OSError("killed")
        moved.append(destination)
        real_replace(source, destination)

    monkeypatch.setattr(files.os, "replace", replace_then_die)
    with pytest.raises(OSError):
        with staged_folder(target) as staging:
            (staging / "result.json").write_text('{"run": 2}')
            (staging / "nucleus.vtu").write_text("two")
    # the new field file is in place, and the old result.json, which would describe it wrongly, is gone
    assert (target / "nucleus.vtu").read_text() == "two" and not (target / "result.json").exists()
    with pytest.raises(ResultFileError, match="holds no result.json"):
        SavedResult.load(target)


def test_an_output_folder_that_cannot_be_written_is_refused_before_anything_is_made(tmp_path):
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(OutputFolderError, match="existing file"):
        files.check_output_folder(tmp_path / "a_file")
    with pytest.raises(OutputFolderError, match="is a file"):
        files.check_output_folder(tmp_path / "a_file" / "below" / "deeper")
    assert files.check_output_folder(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()


# ---------------------------------------------------------------- parsers under arbitrary input
NAMES = Parameters.names()


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(NAMES), st.text(max_size=12))
def test_any_set_value_is_accepted_or_refused_with_a_nucdeform_error_naming_it(name, text):
    try:
        params = Parameters().with_values(_overrides([f"{name}={text}"]))
    except NucdeformError as error:
        assert name in str(error) or "unknown" in str(error) or "nucleus" in str(error), str(error)
        return
    assert Parameters.from_dict(params.to_json_dict()) == params  # what is accepted round-trips


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=30))
def test_any_set_argument_is_a_name_value_pair_or_a_clear_error(text):
    try:
        Parameters().with_values(_overrides([text]))
    except NucdeformError:
        pass


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=200) | st.text(max_size=200).map(str.encode))
def test_any_configuration_file_loads_or_is_refused_with_an_error_naming_it(tmp_path, content):
    file = tmp_path / "cell.toml"
    file.write_bytes(content)
    try:
        load_parameters(file)
    except NucdeformError as error:
        assert "cell.toml" in str(error)


@settings(max_examples=100, deadline=None)
@given(st.dictionaries(st.sampled_from(NAMES), st.floats(allow_nan=False, width=32) | st.integers(-5, 5), max_size=4))
def test_what_to_toml_writes_load_parameters_reads_back(tmp_path_factory, values):
    try:
        params = Parameters().with_values(values)
    except NucdeformError:
        return
    file = tmp_path_factory.mktemp("toml") / "cell.toml"
    file.write_text(params.to_toml(ranges=True))
    assert load_parameters(file) == params


# ---------------------------------------------------------------- result folders on load
def _solve_record():
    return {
        "converged": True,
        "message": "converged",
        "scenario": "full_engulfment",
        "parameters": Parameters().to_json_dict(),
        "quantities": {"aspect_ratio": 1.93, "equatorial_semiaxis_um": 1.87, "nucleus_holding_force_nN": -0.2},
    }


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.sampled_from(["converged", "message", "scenario", "parameters", "quantities", "quantities.aspect_ratio"]),
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=6) | st.lists(st.integers(), max_size=2),
)
def test_a_hand_edited_result_loads_only_if_it_is_valid_and_names_the_field_if_not(tmp_path, field, value):
    record = _solve_record()
    if field.startswith("quantities."):
        record["quantities"][field.split(".")[1]] = value
    else:
        record[field] = value
    folder = tmp_path / "handmade"  # NaN on purpose: not for the suite's strict-JSON check
    folder.mkdir(exist_ok=True)
    (folder / "result.json").write_text(json.dumps(record))
    try:
        loaded = nucdeform.load(folder)
    except ResultFileError as error:
        # a NaN or infinity is not JSON: the file is refused as such; any other fault is named by its field
        named = "not valid JSON" if isinstance(value, float) and not math.isfinite(value) else field.split(".")[0]
        assert named in str(error) and "result.json" in str(error)
        return
    # accepted: then it is what nucdeform writes
    assert isinstance(loaded.converged, bool) and loaded.parameters == Parameters()
    ratio = loaded.quantities["aspect_ratio"]
    assert math.isnan(ratio) or ratio > 0


def test_a_result_folder_with_a_garbage_or_missing_field_file_names_the_file(tmp_path):
    folder = tmp_path / "result"
    folder.mkdir()
    (folder / "result.json").write_text(json.dumps(_solve_record()))
    (folder / "nucleus.vtu").write_text("<VTKFile> garbage")
    loaded = nucdeform.load(folder)
    with pytest.raises(ResultFileError, match="nucleus.vtu"):
        loaded.fields("nucleus")
    with pytest.raises(ResultFileError, match="actin.vtu"):
        loaded.fields("actin")
