# A complete log whose verdict is a violation: exit 2, as the run itself would.
argv: [report, "{corpus}/logs/violated.jsonl", --out, "{tmp}/out"]
exit: 2
out:
  - '{tmp}/out/report.md'
  - '{tmp}/out/timeline.png'
