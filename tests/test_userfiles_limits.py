"""Any file gets an answer: files too large, too deep or with aliases that expand beyond
bounds are one located line each, never a traceback, a hang or gigabytes of memory."""

import pytest
import yaml
from hypothesis import given, strategies as st

from skillweave.userfiles import ALIAS_BUDGET, MAX_BYTES, MAX_DEPTH, UserFileError, loads


def problems(text):
    with pytest.raises(UserFileError) as e:
        loads(text, "f.yaml")
    return [str(p) for p in e.value.problems]


def test_nesting_deeper_than_the_limit_is_refused_where_it_goes_too_deep():
    block = "".join(" " * i + "- \n" for i in range(MAX_DEPTH + 5))
    assert problems(block) == [f"f.yaml:{MAX_DEPTH + 1}:{MAX_DEPTH + 1}: (document): "
                               f"nested more than {MAX_DEPTH} levels deep"]
    flow = "a: " + "[" * 20000 + "]" * 20000  # the file of the issue: 20,000 levels
    assert len(problems(flow)) == 1
    ok = "a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)
    assert loads(ok).data["a"] is not None


def test_a_billion_laughs_is_refused_at_its_first_alias():
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(8):
        prev, name = chr(97 + i), chr(98 + i)
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    found = problems("\n".join(lines))
    assert len(found) == 1 and found[0].startswith("f.yaml:2:8: (document): aliases expand the file to ")


def test_aliases_within_the_budget_load_as_shared_values():
    doc = loads("base: &b {speed: 1.0}\nteam: [*b, *b]\n")
    assert doc.data["team"] == [{"speed": 1.0}, {"speed": 1.0}]
    assert doc.where(("team", 1)) == (2, 12)


@given(st.integers(1, 9), st.integers(1, 4))
def test_alias_expansion_is_counted_exactly(width, levels):
    lines = ["l0: &l0 [" + ", ".join(["x"] * width) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    text = "\n".join(lines)
    expanded = sum((width ** (j + 1) - 1) // (width - 1) if width > 1 else j + 1
                   for j in range(1, levels + 2)) + 1  # every list of every key, and the root
    written = (width + 1) + levels + 1  # l0's list and items, one list per level, the root
    if expanded - written > ALIAS_BUDGET:
        assert "aliases expand" in problems(text)[0]
    else:
        assert loads(text).data == yaml.safe_load(text)


def test_a_file_larger_than_the_limit_is_refused_unread():
    assert problems("x: " + "a" * MAX_BYTES) == ["f.yaml:1:1: (document): the file is larger than 16 MB"]


def test_tags_beyond_plain_values_are_refused():
    assert problems("a: !!python/object:os.system x\n") == [
        "f.yaml:1:4: a: unsupported tag tag:yaml.org,2002:python/object:os.system"]
