"""State machines against an independent reference interpreter of the same semantics."""

from hypothesis import given, settings, strategies as st

from engine_helpers import Script, make_runner, run_to_end
from skillweave.behaviors.containers import StateMachine

OUTCOMES = ("a", "b")
ENDS = ("x", "y")
LIMIT = 40  # state exits compared (machines may loop forever)


@st.composite
def machines(draw):
    n = draw(st.integers(1, 5))
    names = [f"s{i}" for i in range(n)]
    targets = st.sampled_from(names + list(ENDS))
    spec = {}
    for name in names:
        on = draw(st.lists(st.sampled_from(OUTCOMES), max_size=2, unique=True))
        spec[name] = dict(
            plan=draw(st.lists(st.tuples(st.integers(1, 3), st.sampled_from(OUTCOMES)), min_size=1, max_size=4)),
            transitions={o: draw(targets) for o in OUTCOMES},
            retry=(draw(st.integers(0, 2)), on),
            recovery=draw(st.none() | st.sampled_from(names)) if on else None,
        )
    return names[0], spec


def reference(initial, spec):
    """The exits ``(state, outcome)`` and the number of ticks, read straight off the rules."""
    entries = {s: 0 for s in spec}
    exits, ticks = [], 0
    current, tries = initial, 0
    entries[current] += 1
    while len(exits) < LIMIT:
        s = spec[current]
        n, out = s["plan"][min(entries[current], len(s["plan"])) - 1]
        ticks += n
        exits.append((current, out))
        times, on = s["retry"]
        if out in on and tries < times:
            tries += 1
            entries[current] += 1
            continue
        if out in on and s["recovery"] is not None:
            nxt = s["recovery"]
        else:
            nxt = s["transitions"][out]
        if nxt in ENDS:
            return exits, ticks, nxt
        current, tries = nxt, 0
        entries[current] += 1
    return exits, ticks, None


@settings(max_examples=200, deadline=None)
@given(machines())
def test_state_machine_matches_the_reference(m):
    initial, spec = m
    script = Script()
    sm = StateMachine(list(ENDS), initial=initial)
    for name, s in spec.items():
        times, on = s["retry"]
        sm.add(name, script.state(*s["plan"], outcomes=OUTCOMES), s["transitions"],
               retry=(times, on) if on else None, recovery=s["recovery"])
    runner, clock, events = make_runner(sm)
    runner.start()
    exits = []
    ticks = 0
    while not runner.done and len(exits) < LIMIT:
        runner.tick()
        clock.advance(0.1)
        ticks += 1
        exits = [(e.path.rsplit("/", 1)[1], e.data["outcome"]) for e in events
                 if e.kind == "state.exited" and e.path != "/b"]
    expected, expected_ticks, outcome = reference(initial, spec)
    assert exits[:LIMIT] == expected
    assert ticks == expected_ticks
    assert runner.outcome == outcome


@st.composite
def concurrencies(draw):
    n = draw(st.integers(1, 4))
    names = [f"c{i}" for i in range(n)]
    children = {c: (draw(st.integers(1, 4)), draw(st.sampled_from(OUTCOMES))) for c in names}
    conditions = []
    for _ in range(draw(st.integers(1, 3))):
        mode = draw(st.sampled_from(["all", "any"]))
        listed = draw(st.lists(st.sampled_from(names), min_size=1, max_size=n, unique=True))
        conditions.append((draw(st.sampled_from(ENDS)), mode,
                           {c: draw(st.lists(st.sampled_from(OUTCOMES), min_size=1, unique=True)) for c in listed}))
    return children, conditions


def concurrency_reference(children, conditions):
    """Children end in tick order (ties in declaration order); the first condition that holds wins."""
    results = {}
    order = sorted(children, key=lambda c: (children[c][0], list(children).index(c)))
    for c in order:
        results[c] = children[c][1]
        for outcome, mode, when in conditions:
            hits = [results.get(k) in v for k, v in when.items()]
            if all(hits) if mode == "all" else any(hits):
                return outcome, results, c
    return None, results, None


@settings(max_examples=200, deadline=None)
@given(concurrencies())
def test_concurrency_matches_the_reference(m):
    from skillweave.behaviors.containers import BehaviorError, Concurrency

    children, conditions = m
    script = Script()
    conc = Concurrency(list(ENDS), conditions)
    for c, (n, out) in children.items():
        conc.add(c, script.state((n, out), outcomes=OUTCOMES))
    runner, clock, events = make_runner(conc)
    runner.start()
    outcome, results, decider = concurrency_reference(children, conditions)
    if outcome is None:
        try:
            run_to_end(runner, clock)
        except BehaviorError as e:
            assert "no condition holds" in str(e)
            return
        raise AssertionError("the engine found an outcome the reference did not")
    assert run_to_end(runner, clock) == outcome
    ended = {e.path.rsplit("/", 1)[1]: e.data["outcome"] for e in events
             if e.kind == "state.exited" and e.path != "/b"}
    assert {c: o for c, o in ended.items() if o != "preempted"} == results
    assert {c for c, o in ended.items() if o == "preempted"} == set(children) - set(results)
    # every child is ticked until it ends; in the last tick only those up to the decider
    last, names = children[decider][0], list(children)
    expected = sum(n if n < last else last - (names.index(c) > names.index(decider))
                   for c, (n, _) in children.items())
    assert len(script.calls("execute")) == expected
