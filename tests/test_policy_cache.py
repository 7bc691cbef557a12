"""The policy cache: hits and misses, disk round trips, pruning, and damaged entries."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from skillweave.policy.cache import PolicyCache, default_folder
from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.policy.planner import option_key, plan, solve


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
    other = plan(mdp, 1, goal(5), (), cache=cache)  # another start: the same solve
    assert (cache.hits, cache.misses, cache.count) == (2, 1, 1)
    assert other.start == 1 and other.expected_duration < first.expected_duration
    assert plan(mdp, 0, ((( ("nowhere", True),),),), (), cache=cache) is None
    assert plan(mdp, 0, ((( ("nowhere", True),),),), (), cache=cache) is None  # "no option" is cached too
    assert (cache.hits, cache.misses) == (3, 2)
    assert cache.bytes > 0


def test_views_share_entries_and_count_their_own():
    mdp = line_mdp()
    shared = PolicyCache()
    a, b = shared.view(), shared.view()
    solve(mdp, goal(5), (), cache=a)
    solve(mdp, goal(5), (), cache=b)
    assert (a.hits, a.misses, b.hits, b.misses) == (0, 1, 1, 0)
    assert shared.count == 1


def test_key_is_a_content_hash():
    a, b = line_mdp(), line_mdp()
    assert a is not b and a.digest == b.digest
    assert option_key(a, goal(5), ()) == option_key(b, goal(5), ())
    assert option_key(a, goal(5), ()) != option_key(line_mdp(fail=0.2), goal(5), ())
    assert option_key(a, goal(5), ()) != option_key(a, goal(4), ())
    # conditions true in the same states are the same option
    g = (((("at_4", True),), (("at_5", True),)),)
    h = (((("at_5", True),), (("at_4", True),)),)
    assert option_key(a, g, ()) == option_key(a, h, ())
    assert option_key(a, goal(5), ()) == option_key(a, goal(5), (((("at_9", False),),),))
    assert option_key(a, goal(5), ()) != option_key(a, goal(5), (((("at_0", False),),),))


def test_default_folder_follows_xdg(monkeypatch, tmp_path):
    assert default_folder({"XDG_CACHE_HOME": str(tmp_path)}) == tmp_path / "skillweave" / "policies"
    monkeypatch.setenv("HOME", str(tmp_path))
    assert default_folder({}) == tmp_path / ".cache" / "skillweave" / "policies"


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
    for start in range(6):  # every start state from the one entry
        assert plan(mdp, start, goal(5), (), cache=other).expected_duration == pytest.approx(
            plan(mdp, start, goal(5), ()).expected_duration)
    assert other.misses == 0


def test_truncated_and_corrupted_entries_are_ignored_and_recomputed(tmp_path, caplog):
    mdp = line_mdp()
    first = PolicyCache(tmp_path)
    plan(mdp, 0, goal(5), (), cache=first)
    plan(mdp, 0, goal(4), (), cache=first)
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


def _reframe(path, payload: bytes) -> None:
    """Write ``payload`` into an entry with a valid checksum: only its content is wrong."""
    from skillweave.policy.cache import _frame
    path.write_bytes(_frame(payload))


def _payload(path) -> bytes:
    from skillweave.policy.cache import _unframe
    return _unframe(path.read_bytes())


@pytest.mark.parametrize("damage", [
    lambda p: b"{not json" + p[p.index(b"\n"):],                     # header not JSON
    lambda p: p[:-8],                                                  # arrays too short
    lambda p: p.replace(b'"size": 6', b'"size": 5'),                  # wrong shape
    lambda p: p.replace(b'"variables": ["s"]', b'"variables": ["x"]'),  # no such variable
    lambda p: p.replace(b'"dtype": "<i2"', b'"dtype": "<f8"'),        # not an action array
    lambda p: b"\xff\xfe" + p,                                        # not text
    lambda p: b"[1, 2]\n" + p[p.index(b"\n") + 1:],                   # header not a mapping
])
def test_entries_with_a_valid_checksum_but_unusable_content_are_misses(tmp_path, damage, caplog):
    mdp = line_mdp()
    fresh = plan(mdp, 0, goal(5), (), cache=PolicyCache(tmp_path))
    (entry,) = tmp_path.glob("*.policy")
    _reframe(entry, damage(_payload(entry)))
    cache = PolicyCache(tmp_path)
    again = plan(mdp, 0, goal(5), (), cache=cache)
    assert (cache.hits, cache.misses, cache.corrupted) == (0, 1, 1)
    assert "ignoring and recomputing" in caplog.text
    assert again.expected_duration == pytest.approx(fresh.expected_duration)
    reopened = PolicyCache(tmp_path)  # the recomputed entry replaced the bad one
    plan(mdp, 0, goal(5), (), cache=reopened)
    assert (reopened.hits, reopened.corrupted) == (1, 0)


def test_an_entry_of_another_model_is_a_miss(tmp_path):
    mdp, other = line_mdp(), line_mdp(fail=0.2)
    plan(mdp, 0, goal(5), (), cache=PolicyCache(tmp_path))
    (entry,) = tmp_path.glob("*.policy")
    entry.rename(tmp_path / (option_key(other, goal(5), ()) + ".policy"))
    cache = PolicyCache(tmp_path)
    assert plan(other, 0, goal(5), (), cache=cache) is not None
    assert (cache.hits, cache.misses, cache.corrupted) == (0, 1, 1)


def test_kill_between_write_and_rename(tmp_path):
    script = textwrap.dedent(f"""
        import os, sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from test_policy_cache import line_mdp, goal
        from skillweave.policy.cache import PolicyCache, default_folder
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
    one = solve(mdp, goal(5), ())
    cap = 2 * (one.nbytes + 512) + 10
    cache = PolicyCache(max_bytes=cap)
    for g in (1, 2, 3, 4, 5):
        plan(mdp, 0, goal(g), (), cache=cache)
    assert cache.count == 2 and cache.bytes <= cap


def test_entries_are_written_without_fsync(tmp_path, monkeypatch):
    """An entry is derived data its checksum guards: storing it syncs nothing."""
    synced = []
    monkeypatch.setattr(os, "fsync", lambda fd: synced.append(fd))
    cache = PolicyCache(tmp_path)
    for g in (1, 2, 3, 4, 5):
        plan(line_mdp(), 0, goal(g), (), cache=cache)
    cache.close()
    assert len(list(tmp_path.glob("*.policy"))) == 5 and (tmp_path / "index.json").exists()
    assert synced == []


def test_a_cache_folder_that_cannot_be_written_leaves_the_cache_in_memory(tmp_path):
    mdp = line_mdp()
    blocked = tmp_path / "a file"
    blocked.write_text("not a folder")
    cache = PolicyCache(folder=blocked / "policies")      # cannot even be made
    assert cache.folder is None and "a file" in cache.disk_error
    assert solve(mdp, goal(5), (), cache=cache) is not None
    assert solve(mdp, goal(5), (), cache=cache) is not None
    assert (cache.hits, cache.misses) == (1, 1)

    folder = tmp_path / "policies"
    cache = PolicyCache(folder=folder)
    folder.rmdir()
    folder.write_text("the folder went away")             # every write now fails
    assert solve(mdp, goal(4), (), cache=cache) is not None
    assert cache.folder is None and cache.disk_error
    cache.close()                                          # nothing left to write: no error
    assert solve(mdp, goal(4), (), cache=cache) is not None
    assert cache.hits == 1
