# The disk fills up while the timeline is written: one line naming the file; the log is untouched.
argv: [report, "{tmp}/out/mission.jsonl"]
keep: "{tmp}/out/mission.jsonl"
setup:
  - {copy: "{corpus}/logs/holds.jsonl", to: "{tmp}/out/mission.jsonl"}
process:
  fsize: 4000
exit: 1
out:
  - '{tmp}/out/timeline.png: cannot write: File too large'
