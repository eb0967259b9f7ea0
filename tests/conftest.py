import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


def _refuse_constant(name):
    raise ValueError(f"{name} is not JSON")


@pytest.fixture(scope="session", autouse=True)
def every_json_file_the_tests_write_is_strict(tmp_path_factory):
    """After the session, every .json file written under the tests' temporary folders is read
    with a strict parser (no NaN, no Infinity), except the malformed files the bad-input
    tests make on purpose, in folders named 'handmade'."""
    yield
    base = tmp_path_factory.getbasetemp()
    bad = []
    for file in base.rglob("*.json"):
        if "handmade" in file.as_posix():
            continue
        try:
            json.loads(file.read_text(encoding="utf-8"), parse_constant=_refuse_constant)
        except (ValueError, UnicodeDecodeError) as error:
            bad.append(f"{file.relative_to(base)}: {error}")
    assert not bad, "JSON files that strict readers refuse:\n" + "\n".join(bad)
