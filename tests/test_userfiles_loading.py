"""The event-loop composer of ``userfiles.loads`` against PyYAML's own composer and
constructor (pure Python) as the independent reference: the same values, and for every
value and key the position PyYAML's node tree gives it."""

import re

import yaml
from hypothesis import given, settings, strategies as st

from skillweave import plainyaml
from skillweave.userfiles import loads


class Reference(yaml.SafeLoader):
    """PyYAML's pure-Python loader with YAML 1.2 booleans, as userfiles reads them."""


Reference.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
Reference.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                list("tTfF"))


def positions(node, path=()):
    """(path, value position, key position or None) of every node, from PyYAML's tree."""
    yield path, (node.start_mark.line + 1, node.start_mark.column + 1), None
    if isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            yield from positions(item, path + (i,))
    elif isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            (p, at, _), *rest = positions(value, path + (key.value,))
            yield p, at, (key.start_mark.line + 1, key.start_mark.column + 1)
            yield from rest


keys = st.text("abcdeghijklm_", min_size=1, max_size=6).map(lambda k: "k" + k)
scalars = (st.none() | st.booleans() | st.integers(-10**12, 10**12) | st.floats(allow_nan=False)
           | st.text(max_size=12))
documents = st.recursive(scalars, lambda inner: st.lists(inner, max_size=5) | st.dictionaries(keys, inner, max_size=5),
                         max_leaves=40)


@settings(max_examples=150, deadline=None)
@given(documents.filter(lambda d: isinstance(d, (list, dict))), st.sampled_from([None, True, False]))
def test_values_and_positions_are_pyyamls(data, flow):
    text = yaml.dump(data, default_flow_style=flow, allow_unicode=True, width=40)
    doc = loads(text)
    assert doc.data == yaml.load(text, Loader=Reference)
    for path, at, key_at in positions(yaml.compose(text, Loader=Reference)):
        assert doc.where(path) == at, (text, path)
        if key_at is not None:
            assert doc.where(path, key=True) == key_at, (text, path)
    assert doc.where(("no such key",)) == doc.where(())


@settings(max_examples=100, deadline=None)
@given(documents.filter(lambda d: isinstance(d, (list, dict))), st.sampled_from([None, True, False]), st.randoms())
def test_positions_do_not_depend_on_the_order_they_are_asked_in(data, flow, rnd):
    """``where`` resumes below the parts a path shares with the one asked before: any order
    of values, keys and missing keys gives each its own answer."""
    text = yaml.dump(data, default_flow_style=flow, allow_unicode=True, width=40)
    doc = loads(text)
    asked = []
    for path, at, key_at in positions(yaml.compose(text, Loader=Reference)):
        asked += [(path, False, at), (path + ("no such key",), False, at), (path + ("no such key",), True, at)]
        if key_at is not None:
            asked.append((path, True, key_at))
    rnd.shuffle(asked)
    for path, key, at in asked:
        assert doc.where(path, key=key) == at, (text, path, key)


def test_written_forms_of_numbers_dates_and_nulls_read_as_pyyaml_reads_them():
    text = ("a: [1.5, -2.25, 1.0e-3, .inf, 0x1F, 017, 1_000, +7, -0, 1:30, 2001-12-14, ~, null, '', true, on, "
            "'3', \"4.5\", !!str 6, !!float 7, !!int '8']\n")
    assert loads(text).data == yaml.load(text, Loader=Reference)


def test_an_alias_inside_the_value_it_names_is_one_located_line():
    try:
        loads("a: &x [1, *x]\n", "f.yaml")
    except Exception as e:  # noqa: BLE001 - the error is the point
        assert str(e) == "f.yaml:1:11: (document): the alias *x is inside the value it names"
    else:
        raise AssertionError("a self-containing alias was loaded")


def test_positions_below_an_alias_are_the_alias_and_keys_skipped_are_not_read():
    doc = loads("base: &b {speed: 1.0, arm: {reach: 2}}\nteam:\n  - *b\n")
    assert doc.data["team"][0] is doc.data["base"]
    assert doc.where(("team", 0, "arm", "reach")) == (3, 5) and doc.where(("base", "arm", "reach")) == (1, 36)
    try:
        loads("a: 1\na: !!python/object:os.system x\n? [b]\n: !!bad 2\n", "f.yaml")
    except Exception as e:  # noqa: BLE001
        assert str(e).splitlines() == ["f.yaml:2:1: a: duplicate key (first at line 1)",
                                       "f.yaml:3:3: (document): keys must be plain scalars"]


ROWS = ["a: [1, 'x]', \"y, z\", 2.5]  # c [9]\nb: {p: [1, 2], q: [3, [4, 5]]}\n",
        "é: [1, 2]\nü ü: {x: [ 1 ,  2 ]}\n",
        "a: [1, 2]\r\nb: [3, 4]\r\n",
        "a:\r  [1, 2]\rb: [3, &q 4, !!str 5]\r",
        "\ufeffa: [1, 2]\nb: [3, 4]\n",
        "[1, 2, 3]\n",
        "- [a, b]\n- [c, [d]]\n- []\n",
        "a: \"\u2028\"\nb: [1, 2]\nc: [\"\u2028\", 3]\n",
        "a: [1,\n  2]\nb: [x, y]\n"]


def test_items_of_a_row_are_found_again_where_pyyaml_puts_them():
    """A flow list of scalars on one line keeps no position per item: each is read again from
    its line, across quoting, line breaks of every kind, a byte-order mark and nesting."""
    for text in ROWS:
        doc = loads(text)
        for path, at, _ in positions(yaml.compose(text, Loader=Reference)):
            assert doc.where(path) == at, (text, path)
            assert doc.where(path + ("no such key",)) == doc.where(path + (99,)) == at, (text, path)


def _plain_reading(text):
    """``plainyaml.compose`` on its own, with the positions table of a ``Document``."""
    from skillweave.userfiles import Document, _PlainScalars, _Positions

    positions = _Positions(text)
    data, positions.root = plainyaml.compose(plainyaml.lines_of(text), _PlainScalars().value, positions.add)
    return Document("<string>", data, positions)


def _same_as_pyyaml(doc, text):
    assert doc.data == yaml.load(text, Loader=Reference), text
    for path, at, key_at in positions(yaml.compose(text, Loader=Reference)):
        assert doc.where(path) == at, (text, path)
        if key_at is not None:
            assert doc.where(path, key=True) == key_at, (text, path)


@settings(max_examples=150, deadline=None)
@given(documents.filter(lambda d: isinstance(d, (list, dict))), st.sampled_from([None, False]),
       st.integers(1, 4))
def test_the_line_reader_reads_as_pyyaml_or_leaves_the_text_to_libyaml(data, flow, indent):
    text = yaml.dump(data, default_flow_style=flow, allow_unicode=True, width=60, indent=indent)
    try:
        doc = _plain_reading(text)
    except plainyaml.NotPlain:
        return
    _same_as_pyyaml(doc, text)


PLAIN = ["a: 1\nb:\n  c: [1.5, -2, x y]  # row\n  d: {e: 1, f: 'g h', i: [], j: [k, \"l\"]}\n",
         "list:\n- a\n- b: 1\n  c: [2]\n-   d\nafter: ~\n",
         "# head\n\n- [a, b]\n- {}\n- 'q # not a comment'\n",
         "k:\n    deep:\n        deeper: it's, so \"it\" is\n    back: 2001-12-14\n",
         "x: -1.5\ny: on\nz: 0x1F\nw: .inf\nv: 1_000\n",
         "[1, 2, 3]\n", "scalar\n", "a: [ 1 ,  2 ]\nb: {  c: 1 }\n", "- {p: 0.5, set: {loc: R1, e: []}, q: {}}\n"]
REFUSED = ["a: b\n  c\n", "a:\nb: 1\n", "a: 1\na: 2\n", "a: &x 1\nb: *x\n", "a: |\n  t\n", "a: [1,\n  2]\n",
           "a:\tb\n", "a: é\n", "---\na: 1\n", "a: 1\n- b\n", "-\n  a\n", "a: b: c\n", "a: x#y\n",
           "a: 2001-13-45\n", "", "# only\n", "? a\n: b\n", "a: [1, 2,]\n", "a: {b: 1,}\n", "a: !!str 1\n"]


def test_the_line_reader_reads_the_common_forms_and_refuses_the_rest():
    """What user files mostly are is read without libyaml, exactly as PyYAML reads it; each
    form it leaves to libyaml is refused (and ``loads`` then gives libyaml's answer)."""
    for text in PLAIN:
        try:
            doc = _plain_reading(text)
        except plainyaml.NotPlain:
            raise AssertionError(f"refused {text!r}") from None
        _same_as_pyyaml(doc, text)
    for text in REFUSED:
        try:
            _plain_reading(text)
        except plainyaml.NotPlain:
            continue
        raise AssertionError(f"read {text!r}")


def test_a_file_read_line_by_line_gives_what_its_text_gives(tmp_path):
    """``load`` reads a file without holding its text; a row's items are found again."""
    from skillweave.userfiles import load

    for i, text in enumerate(PLAIN + ROWS):
        path = tmp_path / f"f{i}.yaml"
        path.write_text(text, encoding="utf-8", newline="")
        doc = load(path)
        assert doc.data == loads(text).data, text
        for p, at, _ in positions(yaml.compose(text, Loader=Reference)):
            assert doc.where(p) == at, (text, p)
