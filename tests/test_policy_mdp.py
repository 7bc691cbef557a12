"""The vectorized MDP compiler against a plain enumeration of assignments."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable


@st.composite
def factored_models(draw):
    n_vars = draw(st.integers(1, 3))
    variables = []
    for i in range(n_vars):
        size = draw(st.integers(2, 3))
        domain = tuple(f"v{i}_{j}" for j in range(size))
        kind = draw(st.sampled_from(["plain", "shared", "transient"]))
        variables.append(Variable(f"x{i}", domain, domain[0], shared=kind == "shared",
                                  transient=kind == "transient"))
    actions = []
    for a in range(draw(st.integers(1, 4))):
        v = draw(st.sampled_from(variables))
        value = draw(st.sampled_from(v.domain))
        negate = draw(st.booleans())
        precondition = f"{'not ' if negate else ''}{v.name} == '{value}'"
        k = draw(st.integers(1, 3))
        weights = draw(st.lists(st.integers(1, 5), min_size=k, max_size=k))
        effects = []
        for e, w in enumerate(weights):
            assign = {}
            for target in draw(st.lists(st.sampled_from(variables), max_size=2, unique_by=lambda x: x.name)):
                assign[target.name] = draw(st.sampled_from(target.domain))
            effects.append(Effect(w / sum(weights), f"o{e}", tuple(sorted(assign.items()))))
        actions.append(Action(f"a{a}", "s", "b", (), precondition, tuple(effects),
                              Duration(value=float(draw(st.integers(1, 9))))))
    labels = tuple((f"is_{v.name}_{v.domain[-1]}", f"{v.name} == '{v.domain[-1]}'") for v in variables)
    return SkillMDP(tuple(variables), labels, tuple(actions))


def reference(model):
    """Breadth-first over assignments, closed under every change of shared values."""
    names = [v.name for v in model.variables]
    shared = [v for v in model.variables if v.shared]

    def holds(action, s):
        name, value = action.precondition.replace("not ", "").split(" == ")
        truth = s[name] == value.strip("'")
        return not truth if action.precondition.startswith("not ") else truth

    def apply(s, effect):
        if not effect.assign:
            return s
        out = dict(s)
        for v in model.variables:
            if v.transient:
                out[v.name] = v.initial
        out.update(effect.assign)
        return out

    key = lambda s: tuple(s[n] for n in names)
    seen = {key({v.name: v.initial for v in model.variables})}
    todo = list(seen)
    while todo:
        while todo:
            s = dict(zip(names, todo.pop()))
            for action in model.actions:
                if holds(action, s):
                    for effect in action.effects:
                        t = key(apply(s, effect))
                        if t not in seen:
                            seen.add(t)
                            todo.append(t)
        for s in list(seen):
            for combo in itertools.product(*(v.domain for v in shared)):
                t = dict(zip(names, s))
                t.update({v.name: c for v, c in zip(shared, combo)})
                if key(t) not in seen:
                    seen.add(key(t))
                    todo.append(key(t))
    rows = {}
    for s in seen:
        sd = dict(zip(names, s))
        for a, action in enumerate(model.actions):
            if holds(action, sd):
                dist = {}
                for effect in action.effects:
                    t = key(apply(sd, effect))
                    dist[t] = dist.get(t, 0.0) + effect.probability
                rows[(s, a)] = dist
    return seen, rows


@settings(max_examples=80, deadline=None)
@given(factored_models())
def test_compiler_matches_enumeration(model):
    mdp = model.compile()
    states, rows = reference(model)
    names = [v.name for v in model.variables]
    got = {tuple(mdp.state(i)[n] for n in names) for i in range(mdp.n_states)}
    assert got == states
    assert mdp.n_choices == len(rows)
    for i in range(mdp.n_states):
        s = tuple(mdp.state(i)[n] for n in names)
        assert mdp.index(mdp.state(i)) == i
        enabled = mdp.enabled(i)
        assert enabled == sorted(a for (t, a) in rows if t == s)
        for a in enabled:
            row = mdp.P[a][i]
            dist = {tuple(mdp.state(j)[n] for n in names): p for j, p in zip(row.indices, row.data)}
            want = rows[(s, a)]
            assert set(dist) == set(want)
            for t in want:
                assert dist[t] == pytest.approx(want[t])
            assert mdp.duration(i, a) == model.actions[a].duration.value
        for prop, text in model.labels:
            var, value = text.split(" == ")
            assert (prop in mdp.labels(i)) == (mdp.state(i)[var] == value.strip("'"))
    assert np.allclose(np.asarray(mdp.choice_matrix.sum(axis=1)).ravel(), 1.0)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 140), st.data())
def test_masks_match_the_labels(n_props, data):
    """Conditions evaluated on the labels as bits (several words past 64 propositions)
    against a plain test of each state's labels; a proposition the MDP lacks is false, a
    cube with p and not p holds nowhere."""
    domain = tuple(f"v{k}" for k in range(n_props))
    v = (Variable("x", domain, domain[0]),)
    go = tuple(Action(f"go{k}", "s", "b", (), None, (Effect(1.0, "ok", (("x", d),)),), Duration(value=1.0))
               for k, d in enumerate(domain))
    labels = tuple((f"p{k}", f"x == 'v{k}' or x == 'v{(k * 7) % n_props}'") for k in range(n_props))
    mdp = SkillMDP(v, labels, go).compile()
    props = [f"p{k}" for k in range(n_props)] + ["missing"]
    cube = st.lists(st.tuples(st.sampled_from(props), st.booleans()), max_size=3).map(
        lambda c: tuple(sorted(c)))
    condition = data.draw(st.lists(st.lists(cube, max_size=3).map(tuple), max_size=3).map(tuple))
    want = [all(any(all((p in mdp.labels(i)) == v for p, v in c) for c in dnf) for dnf in condition)
            for i in range(mdp.n_states)]
    assert mdp.mask(condition).tolist() == want


def test_digest_changes_with_content():
    v = (Variable("x", ("a", "b"), "a"),)
    act = lambda p: (Action("go", "s", "b", (), None, (Effect(p, "ok", (("x", "b"),)), Effect(1 - p, "failed")),
                            Duration(value=1.0)),)
    one = SkillMDP(v, (), act(0.9)).compile()
    assert one.digest == SkillMDP(v, (), act(0.9)).compile().digest
    assert one.digest != SkillMDP(v, (), act(0.8)).compile().digest
    assert one.digest != SkillMDP(v, (("x_b", "x == 'b'"),), act(0.9)).compile().digest


def test_unreachable_and_unknown_assignments_are_key_errors():
    v = (Variable("x", ("a", "b", "c"), "a"),)
    mdp = SkillMDP(v, (), (Action("go", "s", "b", (), "x == 'a'", (Effect(1.0, "ok", (("x", "b"),)),),
                                  Duration(value=1.0)),)).compile()
    assert mdp.n_states == 2
    with pytest.raises(KeyError, match="not reachable"):
        mdp.index({"x": "c"})
    with pytest.raises(KeyError, match="not in the domain"):
        mdp.index({"x": "d"})
    with pytest.raises(KeyError, match="lacks variable"):
        mdp.index({})
    with pytest.raises(KeyError, match="unknown variable"):
        SkillMDP(v, (), ()).compile(initial={"y": "a"})


def test_context_and_alike():
    v = (Variable("loc", ("a", "b"), "a"), Variable("carry", ("n", "p"), "n"), Variable("st", ("u", "r"), "u"))
    go = Action("go_b", "s", "b", (), "loc == 'a'", (Effect(1.0, "ok", (("loc", "b"),)),),
                Duration(function="base.t", args=(("origin", "loc"), ("goal", "b"))))
    look = Action("look", "s", "b", (), "st == 'u'", (Effect(1.0, "ok", (("st", "r"),)),), Duration(value=1.0))
    take = Action("take", "s", "b", (), None, (Effect(1.0, "ok", (("carry", "p"),)),), Duration(value=1.0))

    class Base:
        def t(self, origin, goal):
            return 1.0

    mdp = SkillMDP(v, (), (go, look, take)).compile({"base": Base()})
    assert mdp.context(0) == ("loc",)
    assert mdp.context(1) == ("st",)
    assert mdp.context(2) == ("carry",)
    s = mdp.index({"loc": "a", "carry": "n", "st": "u"})
    same_loc = {tuple(mdp.state(int(i)).values()) for i in mdp.alike(s, ("loc",))}
    assert same_loc == {("a", c, t) for c in ("n", "p") for t in ("u", "r")}
    assert list(mdp.alike(s, ())) == list(range(mdp.n_states))


def test_members_alike_share_one_compiled_mdp():
    """A team's memo gives the MDP compiled before only for the same model, initial
    state and duration tables."""
    v = (Variable("loc", ("a", "b"), "a"),)
    go = Action("go_b", "s", "b", (), "loc == 'a'", (Effect(1.0, "ok", (("loc", "b"),)),),
                Duration(function="base.t", args=(("origin", "loc"), ("goal", "b"))))
    model = SkillMDP(v, (), (go,))

    class Base:
        def __init__(self, seconds):
            self.seconds = seconds

        def t(self, origin, goal):
            return self.seconds

    memo = {}
    first = model.compile({"base": Base(2.0)}, memo=memo)
    assert model.compile({"base": Base(2.0)}, memo=memo) is first
    slower = model.compile({"base": Base(3.0)}, memo=memo)
    elsewhere = model.compile({"base": Base(2.0)}, {"loc": "b"}, memo=memo)
    mdps = [v for k, v in memo.items() if k[0] is model]  # the memo keeps reachable states too
    assert len({id(first), id(slower), id(elsewhere)}) == 3 and len(mdps) == 3
    assert slower.duration(slower.initial, 0) == 3.0 and elsewhere.n_states == 1
    assert first.digest == SkillMDP(v, (), (go,)).compile({"base": Base(2.0)}).digest


def test_members_that_start_apart_share_one_compiled_mdp():
    """Where two starts reach each other the same states are reachable: the second
    member gets the first one's MDP (its arrays and memos) from its own start."""
    v = (Variable("loc", ("a", "b", "c"), "a"),)
    go = tuple(Action(f"go_{r}", "s", "b", (), f"loc != '{r}'", (Effect(1.0, "ok", (("loc", r),)),),
                      Duration(value=1.0)) for r in "ab")  # c is left for good
    model = SkillMDP(v, (("at_a", "loc == 'a'"),), go)
    memo = {}
    first = model.compile(memo=memo)
    second = model.compile(initial={"loc": "b"}, memo=memo)
    third = model.compile(initial={"loc": "c"}, memo=memo)  # reaches a and b, not back
    assert second.choice_matrix is first.choice_matrix
    assert second.mask(((( ("at_a", True),),),)) is first.mask(((( ("at_a", True),),),))
    assert (first.state(first.initial), second.state(second.initial)) == ({"loc": "a"}, {"loc": "b"})
    assert third.n_states == 3 and first.n_states == 2
    assert third.state(third.initial) == {"loc": "c"}
