"""Runs that never lie: the hostile-run corpus, the output folder's lock, interrupts, the umask,
and a run killed with SIGKILL at random moments.

Each case in tests/corpus/runs/*.yaml is one thing a hostile but fair user does, with the
exact lines and exit code it must get. Most run in-process through ``main``: a traceback
there is an uncaught exception and fails the test. Cases that need a process of their
own (a signal, a file-size limit standing in for a full disk, root without the right to
write anywhere) run
``main`` in a forked child whose stdout and stderr are kept: no traceback may be in them.
One test runs ``python -m skillweave.shell.cli`` itself, as the user does.
"""

from __future__ import annotations

import glob
import json
import multiprocessing
import os
import random
import re
import resource
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from skillweave.shell.cli import EXIT_CODES, main
from skillweave.events import read_log
from skillweave.shell.outfolder import LOCK, OutFolder

CORPUS = Path(__file__).parent / "corpus" / "runs"
SCENARIO = str(CORPUS / "team" / "hostile.yaml")
CASES = sorted(glob.glob(str(CORPUS / "*.yaml")))
CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH = 1, 2


def _drop_dac_override() -> None:
    """Root without the capabilities that override file modes: still the owner of its
    files (it reads them as an owner), but a folder of mode 555 is read-only to it too."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3, this process
    data = (ctypes.c_uint32 * 6)()  # {effective, permitted, inheritable} x 2 words
    assert libc.capget(header, data) == 0
    mask = ~((1 << CAP_DAC_OVERRIDE) | (1 << CAP_DAC_READ_SEARCH)) & 0xFFFFFFFF
    data[0] &= mask  # effective, first word
    data[1] &= mask  # permitted
    assert libc.capset(header, data) == 0, os.strerror(ctypes.get_errno())


def test_the_corpus_covers_every_case_of_the_issue():
    names = {Path(c).stem for c in CASES}
    assert len(names) >= 40
    for needed in ("report_empty", "report_torn", "report_killed", "report_binary", "report_corrupt_middle",
                   "report_not_events", "report_folder", "report_out_file", "run_duration_negative",
                   "run_duration_nan", "run_duration_inf", "run_seed_negative", "run_out_file", "run_read_only",
                   "run_disk_full", "run_log_is_folder", "run_report_is_folder", "run_sigint", "run_sigterm",
                   "run_locked", "run_leaves_nothing_old"):
        assert needed in names


def _fill(text: str, values: dict) -> str:
    for key, value in values.items():
        text = text.replace("{" + key + "}", str(value))
    return text


def _pattern(line: str, values: dict) -> re.Pattern:
    """An expected line as a regular expression: ``{mss}`` stands for any mission time,
    ``{any}`` for any text (a policy file's hash name)."""
    pattern = re.escape(_fill(line, values))
    pattern = pattern.replace(re.escape("{mss}"), r"\d+:\d\d").replace(re.escape("{any}"), ".+")
    return re.compile("^" + pattern + "$")


def _setup(steps: list, values: dict, held: list) -> None:
    for step in steps or []:
        if "dir" in step:
            os.makedirs(_fill(step["dir"], values), exist_ok=True)
            if "mode" in step:
                os.chmod(_fill(step["dir"], values), int(step["mode"], 8))
        elif "file" in step:
            path = _fill(step["file"], values)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            Path(path).write_text(step.get("text", "a file\n"))
        elif "copy" in step:
            os.makedirs(os.path.dirname(_fill(step["to"], values)), exist_ok=True)
            shutil.copy(_fill(step["copy"], values), _fill(step["to"], values))
        elif "lock" in step:
            held.append(OutFolder(_fill(step["lock"], values)).__enter__())
        else:
            raise AssertionError(f"unknown setup step {step}")


def _in_process(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _as_process(argv: list[str], process: dict, values: dict) -> tuple[int, str, str]:
    """The command in a process of its own, forked from this one (its modules are loaded):
    with a file-size limit (writes past it fail with EFBIG, as on a full disk), without
    root's right to write anywhere, or sent a signal once its loop runs."""
    fsize = process.get("fsize")
    root = process.get("user") == "unprivileged" and os.geteuid() == 0
    streams = os.path.join(values["tmp"], ".stdout"), os.path.join(values["tmp"], ".stderr")

    def command():
        sys.stdout, sys.stderr = (open(path, "w", buffering=1) for path in streams)
        if fsize:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
        if root:
            _drop_dac_override()
        code = main(argv)
        sys.stdout.flush()
        os._exit(code)

    child = multiprocessing.get_context("fork").Process(target=command)
    child.start()
    if "signal" in process:
        _wait_for_loop(os.path.join(values["tmp"], "out", "mission.jsonl"), child.is_alive)
        os.kill(child.pid, getattr(signal, process["signal"]))
    child.join(timeout=120)
    out, err = (Path(path).read_text() for path in streams)
    return child.exitcode, out, err


def _wait_for_loop(log: str, alive) -> None:
    """Until the log holds more than its first line: the team is stepping."""
    while alive():
        if os.path.exists(log) and Path(log).read_bytes().count(b"\n") > 1:
            return
        time.sleep(0.02)


@pytest.mark.parametrize("case", CASES, ids=lambda c: Path(c).stem)
def test_hostile_case_gets_exactly_its_lines_and_exit_code(case, capsys):
    spec = yaml.safe_load(Path(case).read_text())
    process = spec.get("process") or {}
    tmp = tempfile.mkdtemp(prefix="skillweave-hostile-")
    values = {"corpus": CORPUS, "tmp": tmp, "scenario": SCENARIO, "pid": os.getpid()}
    held: list = []
    try:
        _setup(spec.get("setup"), values, held)
        argv = [_fill(a, values) for a in spec["argv"]]
        code, out, err = (_as_process(argv, process, values) if process
                          else _in_process(argv, capsys))
        assert "Traceback" not in out + err
        for stream, expected in ((out, spec.get("out") or []), (err, spec.get("err") or [])):
            lines = stream.splitlines()
            assert len(lines) == len(expected), stream
            for line, want in zip(lines, expected):
                assert _pattern(want, values).match(line), (line, want)
        assert code == spec["exit"]
        if "keep" in spec:  # what was written before the failure is still a readable log
            contents = read_log(_fill(spec["keep"], values))
            assert contents.events and not contents.problems
        if "report" in spec:
            report = Path(tmp, "out", "report.md").read_text().splitlines()
            assert any(_pattern(spec["report"], values).match(line) for line in report)
        for path in spec.get("absent", []):
            assert not os.path.lexists(_fill(path, values))
        for path in spec.get("present", []):
            assert os.path.lexists(_fill(path, values))
    finally:
        for folder in held:
            folder.close()
        for root, dirs, _ in os.walk(tmp):
            for d in dirs:
                os.chmod(os.path.join(root, d), 0o755)
        shutil.rmtree(tmp)


def test_help_says_what_each_exit_code_means(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert EXIT_CODES.strip() in out
    for code in ("0", "1", "2", "3", "130", "143"):
        assert re.search(rf"^  {code} +\S", out, re.M), code


def test_a_second_run_is_refused_while_the_first_runs_and_the_first_keeps_its_own_log(tmp_path, capsys):
    """The issue's first case: two runs into one folder. The second is refused naming the
    first's pid; the first, stopped with SIGTERM, reports its own trace."""
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "skillweave.shell.cli", "run", SCENARIO, "--quiet",
                              "--duration", "3000", "--out", str(out)], stdout=subprocess.PIPE, text=True)
    _wait_for_loop(str(out / "mission.jsonl"), lambda: first.poll() is None)
    busy = f"{out}: in use by another run (pid {first.pid}); wait for it to end or choose another --out\n"
    assert main(["run", SCENARIO, "--quiet", "--duration", "5", "--out", str(out)]) == 1
    assert capsys.readouterr().out == busy
    log = str(out / "mission.jsonl")
    assert main(["report", log]) == 1  # its report would go into the running run's folder
    assert capsys.readouterr().out == busy
    assert main(["report", log, "--out", str(tmp_path / "peek")]) == 3  # a look at the live log
    assert re.match(rf"{re.escape(log)}: the log ends at \d+:\d\d without a verdict: interrupted, "
                    "or still running\n", capsys.readouterr().out)
    first.send_signal(signal.SIGTERM)
    assert first.wait(timeout=120) == 143
    events = read_log(out / "mission.jsonl").events
    assert events[0].kind == "run.started" and events[0].data["duration"] == 3000
    kinds = [e.kind for e in events]
    assert kinds[-1] == "run.verdict" and kinds.count("run.interrupted") == 1
    report = (out / "report.md").read_text()
    assert "by SIGTERM; this report covers the mission until then." in report
    # the lock died with its process: the folder is free again
    assert main(["run", SCENARIO, "--quiet", "--duration", "1", "--out", str(out)]) == 0


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_outputs_follow_the_umask(tmp_path, umask, capsys):
    from skillweave.durable import atomic_write
    from skillweave.events import Event, JsonlSink

    old = os.umask(umask)
    try:
        atomic_write(tmp_path / "a" / "file.txt", "x")
        with JsonlSink(tmp_path / "a" / "log.jsonl") as sink:
            sink(Event(0.0, "run.started"))
    finally:
        os.umask(old)
    for name in ("file.txt", "log.jsonl"):
        assert stat.S_IMODE(os.stat(tmp_path / "a" / name).st_mode) == 0o666 & ~umask


def test_every_output_of_a_run_follows_the_umask(tmp_path, capsys):
    old = os.umask(0o027)
    try:
        assert main(["run", SCENARIO, "--quiet", "--duration", "2", "--out", str(tmp_path / "out"),
                     "--cache", str(tmp_path / "cache")]) == 0
    finally:
        os.umask(old)
    files = [p for p in (tmp_path / "out").rglob("*") if p.is_file()]
    assert {p.name for p in files} >= {"report.md", "timeline.png", "mission.jsonl", LOCK}
    cached = [p for p in (tmp_path / "cache").rglob("*") if p.is_file()]
    assert any(p.suffix == ".policy" for p in cached)
    files += cached
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o640, p


# -- kill anywhere ---------------------------------------------------------------------------

def _child(argv: list[str]) -> None:
    sys.stdout = sys.stderr = open(os.devnull, "w")
    os._exit(main(argv))


def _identity(path: Path) -> tuple:
    """Which write made this file: atomic writes make a new inode, and a reused inode has
    a later mtime."""
    st = path.stat()
    return str(path), st.st_ino, st.st_mtime_ns


def _snapshot(out: Path) -> dict:
    """What the folder holds now: each output's identity, and the log's bytes."""
    snap = {name: _identity(out / name) for name in ("mission.jsonl", "report.md", "timeline.png")
            if (out / name).exists()}
    snap["log"] = (out / "mission.jsonl").read_bytes()
    snap["policies"] = {_identity(p) for p in (out / "policies").rglob("*") if p.is_file()}
    return snap


def _seed_of(log: bytes) -> int:
    return json.loads(log.split(b"\n", 1)[0])["data"]["seed"]


def test_a_run_killed_anywhere_leaves_a_log_report_reads_and_nothing_of_an_earlier_run(tmp_path, capsys):
    """SIGKILL at random moments: while the lock is taken and the old outputs removed, while
    the team runs, while the report is written, and at any moment after the start. After
    every kill the folder holds the outputs of one run only: the earlier run's, untouched
    (the new one died before it cleared them), or the new run's log, which ``report`` reads
    and marks incomplete unless the run had finished."""
    out = tmp_path / "out"
    ctx = multiprocessing.get_context("fork")
    rng = random.Random(14)
    assert main(["run", SCENARIO, "--quiet", "--duration", "6", "--seed", "100", "--out", str(out)]) == 0
    capsys.readouterr()
    outcomes = {"kept the earlier run": 0, "new log, incomplete": 0, "new log, complete": 0}
    kills = 20
    for i in range(kills):
        before = _snapshot(out)
        seed = 101 + i
        child = ctx.Process(target=_child, args=(["run", SCENARIO, "--quiet", "--duration", "6",
                                                   "--seed", str(seed), "--out", str(out)],))
        child.start()
        phase = i % 4
        if phase == 0:  # any moment after the start
            time.sleep(rng.uniform(0.0, 1.5))
        elif phase == 1:  # just after the lock is taken: the old outputs are being removed
            while child.is_alive() and (out / LOCK).read_text().strip() != str(child.pid):
                time.sleep(0.001)
            time.sleep(rng.uniform(0.0, 0.15))
        elif phase == 2:  # the team is running
            while child.is_alive() and _seed_of((out / "mission.jsonl").read_bytes()) != seed:
                time.sleep(0.005)
            time.sleep(rng.uniform(0.0, 0.6))
        else:  # the verdict is logged: the timeline and the report are being written
            while child.is_alive() and b'"run.verdict"' not in (out / "mission.jsonl").read_bytes():
                time.sleep(0.005)
            time.sleep(rng.uniform(0.0, 0.3))
        child.kill()
        child.join()
        after = _snapshot(out)  # a log is always there: it is replaced, never removed
        log = after["log"]
        if _seed_of(log) != seed:
            outcomes["kept the earlier run"] += 1
            assert log == before["log"]
            for name in ("mission.jsonl", "report.md", "timeline.png"):  # untouched or removed
                assert after.get(name, before.get(name)) == before.get(name), name
            assert after["policies"] <= before["policies"]
            continue
        assert not after["policies"] & before["policies"]  # no policy of the earlier run
        for name in ("report.md", "timeline.png"):  # only the new run's, if any
            assert name not in after or after[name] != before.get(name), name
        if "report.md" in after:
            assert f"Seed {seed},".encode() in (out / "report.md").read_bytes()
        code = main(["report", str(out / "mission.jsonl"), "--out", str(tmp_path / "check")])
        printed = capsys.readouterr().out
        assert "Traceback" not in printed
        if b'"run.verdict"' in log:
            outcomes["new log, complete"] += 1
            assert code == 0
        else:
            outcomes["new log, incomplete"] += 1
            assert code == 3
            assert re.search(r"the log ends at \d+:\d\d without a verdict: interrupted, or still running", printed)
    print(outcomes)
    assert sum(outcomes.values()) == kills >= 20
    assert outcomes["new log, incomplete"] >= kills // 5, outcomes
    assert outcomes["new log, complete"], outcomes


def test_the_first_signal_asks_the_loop_to_stop_and_a_second_stops_at_once():
    from skillweave.shell.simulation import StopSignals

    before = signal.getsignal(signal.SIGTERM)
    with StopSignals() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.signum == signal.SIGTERM
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
    assert signal.getsignal(signal.SIGTERM) is before  # handlers are put back


def test_a_strict_reader_refuses_a_corrupt_line_but_skips_a_torn_end():
    from skillweave.events import parse_log, read_jsonl

    good = b'{"time": 0, "kind": "run.started"}\n'
    torn = parse_log(good + b'{"time": 1, "ki')
    assert [e.kind for e in torn.events] == ["run.started"] and torn.torn == 1 and not torn.problems
    unterminated = parse_log(good + b'{"time": 1, "kind": "x"}')  # a last line without its newline
    assert len(unterminated.events) == 2 and not unterminated.torn
    corrupt = parse_log(good + b'{"time": 1, "ki\n' + good)
    assert corrupt.problems == [(2, 13, "(line)", "not JSON: Unterminated string starting at")]
    path = CORPUS / "logs" / "corrupt_middle.jsonl"
    with pytest.raises(ValueError, match=r"corrupt_middle.jsonl:41:10: \(line\): not JSON"):
        list(read_jsonl(path))


def test_a_signal_while_the_scenario_is_checked_leaves_the_folder_untouched(tmp_path, capsys, monkeypatch):
    """Ctrl-C before the run has begun must not cost the user the previous run's outputs.
    The signal is sent to this process from inside the scenario's loading, as if typed
    while the files were being read."""
    import skillweave.shell.simulation as simulation

    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("the earlier run's report")
    load = simulation.load_scenario

    def load_and_interrupt(path, *dirs):
        scenario = load(path, *dirs)
        os.kill(os.getpid(), signal.SIGINT)
        return scenario

    monkeypatch.setattr(simulation, "load_scenario", load_and_interrupt)
    assert main(["run", SCENARIO, "--quiet", "--out", str(out)]) == 130
    assert capsys.readouterr().out == (f"{SCENARIO}: stopped by SIGINT before the run started; "
                                       f"{out} is untouched\n")
    assert os.listdir(out) == ["report.md"]
    assert (out / "report.md").read_text() == "the earlier run's report"
