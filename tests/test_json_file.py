"""stability.json_file: every malformed input file is a named error, never a traceback."""

from __future__ import annotations

import pytest

from stability.json_file import MAX_DEPTH, read_json
from stability.stance_file import StanceFileError, load_stance_file


def _write(tmp_path, text: str):
    path = tmp_path / "input.json"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 100_000 + "]" * 100_000,
         "the file nests arrays or objects too deeply (at most 64 levels are read)"),
        ("[" * 200 + "]" * 200,
         "the file nests arrays or objects 200 levels deep (at most 64 are read)"),
        ('{"mass": 1e400}', "the number 1e400 in the file overflows a double (at most about "
         "1.8e308)"),
        ('{"mass": NaN}', "the file holds NaN, which JSON does not allow; use a number"),
        ('{"mass": -Infinity}', "the file holds -Infinity, which JSON does not allow; use a "
         "number"),
        ('{"mass": ' + "9" * 5000 + "}", "the file holds an unreadable number: "),
        ('{"mass": 48,\n "com": [0, 0 1]}', "not valid JSON at line 2 column 15: Expecting ',' "
         "delimiter"),
    ],
)
def test_malformed_json_is_named(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(StanceFileError) as info:
        read_json(path, StanceFileError)
    assert str(info.value).startswith(f"{path}: {message}")


def test_depth_within_the_limit_reads(tmp_path):
    depth = MAX_DEPTH
    assert read_json(_write(tmp_path, "[" * depth + "]" * depth), StanceFileError) is not None


def test_unreadable_files_are_named(tmp_path):
    with pytest.raises(StanceFileError) as info:
        read_json(tmp_path / "missing.json", StanceFileError, "stance file")
    assert str(info.value) == (
        f"{tmp_path / 'missing.json'}: cannot read the stance file: No such file or directory"
    )
    with pytest.raises(StanceFileError) as info:
        read_json(tmp_path, StanceFileError, "stance file")
    assert str(info.value) == f"{tmp_path}: cannot read the stance file: it is a directory"
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe{}")
    with pytest.raises(StanceFileError, match="the file is not UTF-8 text"):
        read_json(binary, StanceFileError)


def test_stance_file_with_huge_values_is_refused(tmp_path):
    """1e308 masses, positions and friction gave NaN ratios with exit 0; now they are named."""
    contact = {"position": [0, 0, 0], "normal": [0, 0, 1], "mu": 0.4, "max_force": 500.0,
               "effector": "left_foot"}
    import json

    for change, message in [
        ({"mass": 1e308}, "mass = 1e+308: expected a mass of at most 1e+05 kg"),
        ({"com": [1e308, 0, 1]}, "com = [1e+308, 0.0, 1.0]: expected numbers within +-10000 m"),
    ]:
        data = {"mass": 48.0, "com": [0, 0, 1], "contacts": [contact], **change}
        path = _write(tmp_path, json.dumps(data))
        with pytest.raises(StanceFileError) as info:
            load_stance_file(path)
        assert str(info.value).startswith(f"{path}: {message}")
    data = {"mass": 48.0, "com": [0, 0, 1], "contacts": [{**contact, "mu": 1e308}]}
    path = _write(tmp_path, json.dumps(data))
    with pytest.raises(StanceFileError) as info:
        load_stance_file(path)
    assert str(info.value) == (
        f"{path}: contacts[0].mu = 1e+308: expected a coefficient of at most 10 (dry "
        "friction stays below about 2)"
    )
