# The disk fills up while the log is written: one line naming the log, at that moment; the log so far is kept.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "40"]
keep: "{tmp}/out/mission.jsonl"
process:
  fsize: 9000
exit: 1
out:
  - '{tmp}/out/mission.jsonl: cannot write the log: File too large'
