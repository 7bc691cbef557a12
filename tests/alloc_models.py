"""Test models of the allocation baselines: the TIAGo file without its failure outcomes."""

import yaml

from benchmarks.alloc.team import ROBOT_FILE


def write_sure_robot(path):
    """The TIAGo robot file with every failure outcome removed (a deterministic world)."""
    data = yaml.safe_load(ROBOT_FILE.read_text())
    for skill in data["robot"]["skills"].values():
        for action in skill["actions"].values():
            kept = [e for e in action["effects"] if e["outcome"] != "failed"]
            total = sum(e["p"] for e in kept)
            action["effects"] = [{**e, "p": e["p"] / total} for e in kept]
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
