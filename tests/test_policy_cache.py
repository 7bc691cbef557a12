"""The policy cache: hits and misses, disk round trips, pruning, and damaged entries."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from skillweave.policy.cache import PolicyCache
from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.policy.planner import option_key, plan


def line_mdp(n=6, fail=0.1):
    """A corridor s0..s{n-1}: step right (may fail and stay) or left."""
    names = tuple(f"s{i}" for i in range(n))
    actions = []
    for i in range(n):
        if i + 1 < n:
            actions.append(Action(f"right_{i}", "move", "go", (), f"s == 's{i}'",
                                  (Effect(1 - fail, "arrived", (("s", f"s{i + 1}"),)), Effect(fail, "failed")),
                                  Duration(value=2.0)))
        if i > 0:
            actions.append(Action(f"left_{i}", "move", "go", (), f"s == 's{i}'",
                                  (Effect(1.0, "arrived", (("s", f"s{i - 1}"),)),), Duration(value=2.0)))
    labels = tuple((f"at_{i}", f"s == 's{i}'") for i in range(n))
    return SkillMDP((Variable("s", names, "s0"),), labels, tuple(actions)).compile()


def goal(i):
    return ((((f"at_{i}", True),),),)


def test_hits_and_misses_in_memory():
    mdp = line_mdp()
    cache = PolicyCache()
    first = plan(mdp, 0, goal(5), (), cache=cache)
    assert (cache.hits, cache.misses, cache.count) == (0, 1, 1)
    again = plan(mdp, 0, goal(5), (), cache=cache)
    assert again is first and cache.hits == 1
    plan(mdp, 1, goal(5), (), cache=cache)  # another start is another entry
    assert (cache.misses, cache.count) == (2, 2)
    assert plan(mdp, 0, ((( ("nowhere", True),),),), (), cache=cache) is None
    assert plan(mdp, 0, ((( ("nowhere", True),),),), (), cache=cache) is None  # "no option" is cached too
    assert cache.hits == 2
    assert cache.bytes > 0


def test_key_is_a_content_hash():
    a, b = line_mdp(), line_mdp()
    assert a is not b and a.digest == b.digest
    assert option_key(a, 0, goal(5), ()) == option_key(b, 0, goal(5), ())
    assert option_key(a, 0, goal(5), ()) != option_key(line_mdp(fail=0.2), 0, goal(5), ())
    assert option_key(a, 0, goal(5), ()) != option_key(a, 0, goal(4), ())
    # the order of cubes and DNFs does not matter
    g = (((("at_4", True),), (("at_5", True),)),)
    h = (((("at_5", True),), (("at_4", True),)),)
    assert option_key(a, 0, g, ()) == option_key(a, 0, h, ())


def test_disk_round_trip_in_a_new_cache(tmp_path):
    mdp = line_mdp()
    cache = PolicyCache(tmp_path)
    fresh = plan(mdp, 0, goal(5), (), cache=cache)
    other = PolicyCache(tmp_path)
    loaded = plan(mdp, 0, goal(5), (), cache=other)
    assert other.hits == 1 and other.misses == 0
    assert np.array_equal(loaded.policy, fresh.policy)
    assert loaded.expected_duration == fresh.expected_duration
    assert loaded.outcomes == fresh.outcomes
    assert loaded.goal == fresh.goal and loaded.start == fresh.start


def test_truncated_and_corrupted_entries_are_ignored_and_recomputed(tmp_path, caplog):
    mdp = line_mdp()
    plan(mdp, 0, goal(5), (), cache=PolicyCache(tmp_path))
    plan(mdp, 0, goal(4), (), cache=PolicyCache(tmp_path))
    files = sorted(tmp_path.glob("*.policy"))
    assert len(files) == 2
    raw = files[0].read_bytes()
    files[0].write_bytes(raw[: len(raw) // 2])                    # truncated
    flipped = bytearray(files[1].read_bytes())
    flipped[-3] ^= 0xFF
    files[1].write_bytes(bytes(flipped))                          # one byte changed
    cache = PolicyCache(tmp_path)
    a = plan(mdp, 0, goal(5), (), cache=cache)
    b = plan(mdp, 0, goal(4), (), cache=cache)
    assert cache.corrupted == 2 and cache.misses == 2 and cache.hits == 0
    assert "corrupted or truncated" in caplog.text
    assert a.success_probability == pytest.approx(1.0) and b is not None
    # recomputed entries were written back and verify
    again = PolicyCache(tmp_path)
    plan(mdp, 0, goal(5), (), cache=again)
    plan(mdp, 0, goal(4), (), cache=again)
    assert again.hits == 2 and again.corrupted == 0


def test_kill_between_write_and_rename(tmp_path):
    script = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from test_policy_cache import line_mdp, goal
        from skillweave.policy.cache import PolicyCache
        from skillweave.policy.planner import plan
        mdp = line_mdp()
        cache = PolicyCache({str(tmp_path)!r})
        plan(mdp, 0, goal(4), (), cache=cache)          # one entry lands
        os.replace = lambda *a, **k: os._exit(9)        # die after the temp file is written
        plan(mdp, 0, goal(5), (), cache=cache)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 9, done.stderr
    assert list(tmp_path.glob(".tmp-*")), "the temp file of the killed write should be left behind"
    cache = PolicyCache(tmp_path)
    assert not list(tmp_path.glob(".tmp-*"))
    mdp = line_mdp()
    plan(mdp, 0, goal(4), (), cache=cache)
    assert cache.hits == 1
    assert plan(mdp, 0, goal(5), (), cache=cache) is not None
    assert cache.misses == 1


def test_pruning_keeps_the_most_used(tmp_path):
    mdp = line_mdp()
    cache = PolicyCache(tmp_path, capacity=3)
    for _ in range(3):
        plan(mdp, 0, goal(5), (), cache=cache)       # used often
    for g in (1, 2, 3, 4):
        plan(mdp, 0, goal(g), (), cache=cache)
    assert cache.count == 3
    assert len(list(tmp_path.glob("*.policy"))) == 3
    hits = cache.hits
    plan(mdp, 0, goal(5), (), cache=cache)
    assert cache.hits == hits + 1
    reopened = PolicyCache(tmp_path, capacity=3)
    plan(mdp, 0, goal(5), (), cache=reopened)
    assert reopened.hits == 1


def test_byte_cap(tmp_path):
    mdp = line_mdp()
    one = plan(mdp, 0, goal(5), ())
    cap = 2 * (one.policy.nbytes + 64 * len(one.outcomes) + 512) + 10
    cache = PolicyCache(max_bytes=cap)
    for g in (1, 2, 3, 4, 5):
        plan(mdp, 0, goal(g), (), cache=cache)
    assert cache.count == 2 and cache.bytes <= cap
