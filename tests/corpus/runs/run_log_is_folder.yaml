# A folder where mission.jsonl goes.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out"]
setup:
  - {dir: "{tmp}/out/mission.jsonl"}
exit: 1
out:
  - '{tmp}/out/mission.jsonl: a folder is in the way of an output file'
