"""The JSON Schemas shipped for editors agree with the validators: every shipped file
fits its schema, and a corpus file with a mistake of shape is refused by it too."""

import glob
import json
import os

import jsonschema
import pytest

from skillweave.userfiles import load
from skillweave.shell.filekinds import file_kind

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMAS = {kind: os.path.join(ROOT, "skillweave", "schemas", f"{kind}.schema.json")
           for kind in ("scenario", "robot", "task", "map")}
SCHEMAS["behavior"] = os.path.join(ROOT, "behaviors", "schema.json")
SCHEMAS["test"] = os.path.join(ROOT, "skillweave", "shell", "testcase.schema.json")
SHIPPED = sorted(glob.glob(os.path.join(ROOT, pattern)) for pattern in (
    "scenarios/*.yaml", "scenarios/tasks/*.yaml", "robots/*.yaml", "robots/maps/*.yaml", "behaviors/*.yaml",
    "tests/recovery/*.test.yaml"))
SHIPPED = [p for group in SHIPPED for p in group]
CORPUS = sorted(glob.glob(os.path.join(ROOT, "tests", "corpus", "**", "*.yaml"), recursive=True))
SHAPE = ("unknown key", "missing required key")


def validator(kind):
    with open(SCHEMAS[kind]) as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("kind", sorted(SCHEMAS))
def test_each_schema_is_a_valid_json_schema(kind):
    assert validator(kind)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: os.path.relpath(p, ROOT))
def test_every_shipped_file_fits_its_schema(path):
    data = load(path).data
    errors = [e.message for e in validator(file_kind(data)).iter_errors(data)]
    assert errors == []


def shape_mistakes():
    for path in CORPUS:
        with open(path) as f:
            expected = [line for line in f.read().splitlines() if line.startswith("# expect: ")]
        try:
            data = load(path).data
        except Exception:
            continue
        kind = file_kind(data)
        if kind and expected and all(any(s in line for s in SHAPE) for line in expected) \
                and "(document)" not in "".join(expected):
            yield path, kind


@pytest.mark.parametrize("path,kind", list(shape_mistakes()), ids=lambda p: os.path.basename(str(p)))
def test_a_corpus_file_with_a_mistake_of_shape_is_refused_by_its_schema(path, kind):
    data = load(path).data
    assert list(validator(kind).iter_errors(data)), f"{path} fits the {kind} schema"
