"""The bounded memo: computes once, keeps at most its limit, drops the least recently used;
a lazy value: computed once per instance."""

import pytest

from skillweave.memo import Memo, lazy


def test_computes_once_and_remembers_none():
    memo, calls = Memo(4), []
    assert memo.get("a", lambda: calls.append("a")) is None
    assert memo.get("a", lambda: calls.append("again")) is None
    assert calls == ["a"] and len(memo) == 1


def test_bounded_and_least_recently_used_goes_first():
    memo = Memo(2)
    memo.get("a", lambda: 1)
    memo.get("b", lambda: 2)
    memo.get("a", lambda: 0)          # a is used again: b is now the oldest
    memo.get("c", lambda: 3)
    assert len(memo) == 2 and "a" in memo and "c" in memo and "b" not in memo
    assert memo.get("b", lambda: 4) == 4  # recomputed


def test_limit_must_be_positive():
    with pytest.raises(ValueError):
        Memo(0)


def test_peek_computes_nothing_and_counts_as_a_use():
    memo = Memo(2)
    memo.get("a", lambda: 1)
    memo.get("b", lambda: 2)
    assert memo.peek("a") == 1 and memo.peek("z") is None and memo.peek("z", 0) == 0
    assert "z" not in memo and len(memo) == 2
    memo.get("c", lambda: 3)          # a was peeked: b is the oldest
    assert "a" in memo and "b" not in memo


def test_a_lazy_value_is_computed_once_per_instance_on_its_first_read():
    class Thing:
        def __init__(self, x):
            self.x, self.calls = x, 0

        @lazy
        def double(self):
            """Twice x."""
            self.calls += 1
            return 2 * self.x

    a, b = Thing(1), Thing(5)
    assert (a.double, a.double, b.double) == (2, 2, 10)
    assert (a.calls, b.calls) == (1, 1)
    assert Thing.double.__doc__ == "Twice x." and isinstance(Thing.double, lazy)
    a.__dict__["double"] = 7          # as the tests that force a path set one
    assert a.double == 7
