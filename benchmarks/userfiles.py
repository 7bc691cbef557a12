"""Loading user files: a 100,000-line file and the hostile ones (deep, billion laughs).

Prints wall time and peak memory of ``userfiles.loads`` against PyYAML's own loaders on
the same text in the same run (the ratio is the figure; this machine is shared).
Run: .venv/bin/python benchmarks/userfiles.py
"""

import resource
import time

import yaml

from skillweave.userfiles import UserFileError, loads


def lines(n: int) -> str:
    out = ["map: {image: x.pgm, resolution: 0.1}", "regions:"]
    for i in range(n // 4):
        out += [f"  R{i}:", f"    center: [{i % 30}.0, 3.0]", "    size: [1.0, 1.0]", "    worker: [1.0, 1.0]"]
    return "\n".join(out) + "\n"


def laughs() -> str:
    rows = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(8):
        rows.append(f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]")
    return "\n".join(rows)


def timed(fn):
    t = time.perf_counter()
    try:
        fn()
        result = "loaded"
    except UserFileError as e:
        result = e.problems[0].message[:50]
    return time.perf_counter() - t, result


def main() -> None:
    text = lines(100_000)
    mb = len(text) / 2**20
    ours, _ = timed(lambda: loads(text, "big.yaml"))
    c_loader, _ = timed(lambda: yaml.load(text, Loader=yaml.CSafeLoader))
    py_loader, _ = timed(lambda: yaml.load(text, Loader=yaml.SafeLoader))
    print(f"100,000 lines ({mb:.1f} MB): ours {ours:.2f} s; PyYAML CSafeLoader {c_loader:.2f} s "
          f"(ours/C {ours / c_loader:.2f}); SafeLoader {py_loader:.2f} s (ours/pure {ours / py_loader:.2f})")
    for name, hostile in (("20,000 levels deep", "a: " + "[" * 20000 + "]" * 20000),
                          ("billion laughs (9 levels)", laughs())):
        seconds, result = timed(lambda: loads(hostile, "f.yaml"))
        print(f"{name}: {seconds * 1000:.1f} ms -> {result}")
    print(f"peak memory of this process: {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
