"""States: registry, typed parameters, userdata views, the expression language."""

import operator

import pytest
from hypothesis import given, settings, strategies as st

from skillweave.states.base import REQUIRED, State, check_value, register, registry
from skillweave.states.expressions import ExpressionError, compile_expression
from skillweave.states.userdata import Userdata, UserdataError
from skillweave.states.utility import Decide


def test_registry_knows_the_utility_states_and_the_adapter():
    for name in ("utility.wait", "utility.log", "utility.decide", "utility.set",
                 "utility.operator_input", "utility.increment", "pytrees.tree"):
        assert name in registry
        assert registry[name].type_name == name
    assert "nope.nothing" not in registry
    with pytest.raises(KeyError, match="unknown state type"):
        registry["nope.nothing"]


def test_register_refuses_bad_names_and_double_registration():
    with pytest.raises(ValueError):
        register("nodot")
    with pytest.raises(ValueError, match="registered twice"):
        @register("utility.wait")
        class Other(State):
            pass


def test_parameters_come_from_the_constructor_annotations():
    params = registry["utility.log"].parameters()
    assert params["message"] == (str, REQUIRED)
    assert params["level"] == (str, "info")
    assert registry["utility.wait"].parameters() == {"duration": (float, REQUIRED)}


@pytest.mark.parametrize("value, annotation, ok", [
    (1, float, True), (1.5, int, False), (True, int, False), ("a", str, True),
    (["a", "b"], list[str], True), (["a", 1], list[str], False), ({"a": "x"}, dict[str, str], True),
    ({"a": 1}, dict[str, str], False), (None, str | None, True), (3, str | None, False),
])
def test_check_value(value, annotation, ok):
    assert (check_value(value, annotation) is None) == ok


def test_userdata_view_enforces_declarations_and_remaps():
    data = {"goal": "A1"}
    ud = Userdata(data, input_keys=["target"], output_keys=["pose"], remap={"target": "goal"}, path="/b/s")
    assert ud["target"] == "A1"
    ud["pose"] = 3
    assert data == {"goal": "A1", "pose": 3}
    with pytest.raises(UserdataError, match=r"/b/s: userdata key 'secret': not declared"):
        ud["secret"]
    with pytest.raises(UserdataError, match=r"/b/s: userdata key 'target': cannot be written: an input-only key"):
        ud["target"] = 1
    empty = Userdata({}, input_keys=["x"], path="/b/t")
    with pytest.raises(UserdataError, match="read before anything wrote it"):
        empty["x"]


def test_decide_state_picks_the_first_true_case():
    d = Decide({"many": "n > 3", "some": "n > 0 and mode in ['a', 'b']"}, "none")
    assert d.outcomes == ("many", "some", "none") and d.input_keys == ("mode", "n")
    ud = Userdata({"n": 2, "mode": "b"}, input_keys=d.input_keys)
    assert d.execute(ud) == "some"


# -- the expression language against an independent evaluator of the same tree --------

names = st.sampled_from(["a", "b", "c", "flag"])
literals = st.one_of(st.integers(-5, 5), st.sampled_from(["'x'", "'y'"]))


def _atom():
    return st.one_of(names.map(lambda n: ("name", n)), literals.map(lambda v: ("lit", v)))


def _cmp():
    return st.tuples(st.sampled_from(["==", "!=", "<", "<=", ">", ">="]), _atom(), _atom()).map(
        lambda t: ("cmp",) + t)


def _member():
    return st.tuples(_atom(), st.lists(literals, max_size=3), st.booleans()).map(lambda t: ("in",) + t)


trees = st.recursive(
    st.one_of(_cmp(), _member(), names.map(lambda n: ("name", n))),
    lambda sub: st.one_of(st.tuples(st.just("not"), sub),
                          st.tuples(st.sampled_from(["and", "or"]), sub, sub)),
    max_leaves=8)


def render(t) -> str:
    kind = t[0]
    if kind == "name":
        return t[1]
    if kind == "lit":
        return str(t[1])
    if kind == "cmp":
        return f"{render(t[2])} {t[1]} {render(t[3])}"
    if kind == "in":
        return f"{render(t[1])} {'not in' if t[3] else 'in'} [{', '.join(map(str, t[2]))}]"
    if kind == "not":
        return f"not ({render(t[1])})"
    return f"({render(t[1])}) {kind} ({render(t[2])})"


def reference(t, env):
    kind = t[0]
    if kind == "name":
        return env[t[1]]
    if kind == "lit":
        v = t[1]
        return v.strip("'") if isinstance(v, str) else v
    if kind == "cmp":
        ops = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
               ">": operator.gt, ">=": operator.ge}
        return ops[t[1]](reference(t[2], env), reference(t[3], env))
    if kind == "in":
        items = [v.strip("'") if isinstance(v, str) else v for v in t[2]]
        found = reference(t[1], env) in items
        return not found if t[3] else found
    if kind == "not":
        return not reference(t[1], env)
    left = reference(t[1], env)
    if kind == "and":
        return bool(left) and bool(reference(t[2], env))
    return bool(left) or bool(reference(t[2], env))


@settings(max_examples=300, deadline=None)
@given(trees, st.integers(-5, 5), st.integers(-5, 5), st.sampled_from(["x", "y"]), st.booleans())
def test_expressions_agree_with_a_reference_evaluator(tree, a, b, c, flag):
    env = {"a": a, "b": b, "c": c, "flag": flag}
    text = render(tree)
    expr = compile_expression(text)
    try:
        expected = reference(tree, env)
    except TypeError:  # e.g. 'x' < 3: both must refuse
        with pytest.raises(ExpressionError):
            expr.evaluate(env)
        return
    assert bool(expr.evaluate(env)) == bool(expected)
    assert expr.names <= set(env)


@pytest.mark.parametrize("text, offset", [
    ("x >", 3), ("(a and b", 8), ("a b", 2), ("x in 3", 5), ("a == @", 5), ("", 0), ("not", 3),
])
def test_syntax_errors_are_located(text, offset):
    with pytest.raises(ExpressionError) as err:
        compile_expression(text)
    assert err.value.offset == offset


def test_expressions_never_reach_python():
    for text in ("__import__('os')", "a.b", "a + 1", "lambda: 1", "a[0]"):
        with pytest.raises(ExpressionError):
            compile_expression(text)
    assert compile_expression("x == 'a b' and n >= 2.5").evaluate({"x": "a b", "n": 3})
    with pytest.raises(ExpressionError, match="unknown name 'zz'"):
        compile_expression("zz").evaluate({})


class PluginState(State):
    outcomes = ("done",)

    def execute(self, userdata):
        return "done"


def test_entry_points_add_state_types():
    from importlib.metadata import EntryPoint

    from skillweave.states.base import register_entry_points

    register_entry_points([EntryPoint("plugin.hello", f"{__name__}:PluginState", "skillweave.states")])
    assert registry["plugin.hello"] is PluginState and PluginState.type_name == "plugin.hello"
