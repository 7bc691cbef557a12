"""Foundation modules: clocks, events and their durable log, atomic writes, located YAML."""

import importlib
import inspect
import os
import pkgutil

import pytest
from hypothesis import given, strategies as st

import skillweave
from skillweave.clock import SimClock
from skillweave.durable import atomic_write
from skillweave.errors import InputError, RunError
from skillweave.events import Event, EventBus, JsonlSink, read_jsonl
from skillweave.userfiles import Problems, UserFileError, format_path, loads


def test_sim_clock_moves_only_when_stepped_and_never_back():
    clock = SimClock()
    assert clock.now() == 0.0
    clock.advance(0.5)
    clock.sleep_until(2.0)
    assert clock.now() == 2.0
    with pytest.raises(ValueError):
        clock.advance(-1)
    with pytest.raises(ValueError):
        clock.set(1.0)


def test_two_buses_do_not_share_subscribers():
    a, b = EventBus(), EventBus()
    seen = []
    unsubscribe = a.subscribe(seen.append)
    b.emit(Event(0, "x"))
    a.emit(Event(1, "y"))
    unsubscribe()
    a.emit(Event(2, "z"))
    assert [e.kind for e in seen] == ["y"]


def test_jsonl_sink_round_trips_and_skips_a_torn_last_line(tmp_path):
    log = tmp_path / "log.jsonl"
    with JsonlSink(log) as sink:
        sink(Event(1.5, "state.entered", "M1", "/a/b", {"outcome": "done", "labels": {"x", "a"}}))
        sink(Event(2.0, "log", "M2", "", {"message": "hi"}))
    with open(log, "a") as f:
        f.write('{"time": 3, "kind": "trunc')
    events = list(read_jsonl(log))
    assert [e.kind for e in events] == ["state.entered", "log"]
    assert events[0].data["labels"] == ["a", "x"]
    assert events[0].path == "/a/b" and events[0].source == "M1"


def test_atomic_write_replaces_whole_file_and_leaves_no_temp(tmp_path):
    target = tmp_path / "sub" / "f.bin"
    atomic_write(target, b"old")
    atomic_write(target, "new")
    assert target.read_bytes() == b"new"
    assert os.listdir(target.parent) == ["f.bin"]


def test_yaml_positions_and_duplicate_keys():
    doc = loads("a: 1\nb:\n  - x: 2\n    y: [1, 2]\n", "f.yaml")
    assert doc.where(("b", 0, "y", 1)) == (4, 12)
    assert doc.where(("b", 0, "x"), key=True) == (3, 5)
    assert doc.where(("b", 0, "missing")) == (3, 5)
    with pytest.raises(UserFileError) as e:
        loads("a: 1\nb: 2\na: 3\n", "f.yaml")
    assert str(e.value) == "f.yaml:3:1: a: duplicate key (first at line 1)"


@pytest.mark.parametrize("text,where", [("a: [1,\n", "f.yaml:2:1"), ("a: 'x\n", "f.yaml:2:1"),
                                        ("", "f.yaml:1:1"), ("a:\n\tb: 1\n", "f.yaml:2:1")])
def test_yaml_syntax_errors_are_one_located_line(text, where):
    with pytest.raises(UserFileError) as e:
        loads(text, "f.yaml")
    lines = str(e.value).splitlines()
    assert len(lines) == 1 and lines[0].startswith(where + ": (document): ")


def test_yaml_loader_is_safe():
    with pytest.raises(UserFileError):
        loads("a: !!python/object/apply:os.system ['true']\n", "f.yaml")


def test_problems_collects_all_and_formats_paths():
    doc = loads("states:\n  - name: go\n    type: x\n", "b.yaml")
    problems = Problems(doc)
    problems.error(("states", 0, "type"), "unknown state type 'x'")
    problems.error(("states", 0, "transitions"), "missing")
    with pytest.raises(UserFileError) as e:
        problems.raise_if_any()
    assert str(e.value).splitlines() == ["b.yaml:2:5: states[0].transitions: missing",
                                         "b.yaml:3:11: states[0].type: unknown state type 'x'"]


@given(st.lists(st.one_of(st.integers(0, 9), st.from_regex(r"[a-z]{1,4}", fullmatch=True)), max_size=5))
def test_format_path_shape(path):
    text = format_path(tuple(path))
    assert text == "(document)" if not path else all(str(p) in text for p in path)


def test_only_true_and_false_are_booleans():
    data = loads("retry: {on: [failed]}\nflags: [yes, no, off, true, False]\n", "f.yaml").data
    assert data == {"retry": {"on": ["failed"]}, "flags": ["yes", "no", "off", True, False]}


def test_every_public_error_is_a_user_input_or_a_run_time_error():
    found = {}
    packages = [skillweave] + [importlib.import_module(f"skillweave.{layer}")
                               for layer in ("robots", "states", "behaviors", "policy", "coordinator")]
    for package in packages:  # the layers live in folders of their own (pyproject.toml)
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            module = importlib.import_module(info.name)
            for name, cls in inspect.getmembers(module, inspect.isclass):
                if (issubclass(cls, BaseException) and cls.__module__ == info.name
                        and info.name != "skillweave.errors" and not name.startswith("_")):
                    found[f"{info.name}.{name}"] = cls
    assert "skillweave.userfiles.UserFileError" in found
    assert "skillweave.states.base.ParameterError" in found
    outside = [name for name, cls in found.items() if not issubclass(cls, (InputError, RunError))]
    assert not outside, f"errors below neither InputError nor RunError: {outside}"
