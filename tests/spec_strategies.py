"""Hypothesis strategies shared by the specification tests: formulas and lasso words."""

from hypothesis import strategies as st

from skillweave.coordinator.ltl import FALSE, TRUE, And, Formula, Or, prop

PROPS = ("a", "b", "c")
UNARY = ("!", "X", "F", "G")
BINARY = ("->", "<->", "U", "R", "W", "M")


def formulas(props=PROPS, max_leaves=8):
    leaves = st.sampled_from([prop(p) for p in props] + [TRUE, FALSE])

    def extend(children):
        return st.one_of(
            st.tuples(st.sampled_from(UNARY), children).map(lambda t: Formula(t[0], (t[1],))),
            st.tuples(st.sampled_from(BINARY), children, children).map(
                lambda t: Formula(t[0], (t[1], t[2]))),
            st.lists(children, min_size=2, max_size=3).map(lambda xs: And(*xs)),
            st.lists(children, min_size=2, max_size=3).map(lambda xs: Or(*xs)),
        )
    return st.recursive(leaves, extend, max_leaves=max_leaves)


def letters(props=PROPS):
    return st.frozensets(st.sampled_from(sorted(props)))


def lassos(props=PROPS, prefix=4, cycle=4):
    return st.tuples(st.lists(letters(props), max_size=prefix),
                     st.lists(letters(props), min_size=1, max_size=cycle))
