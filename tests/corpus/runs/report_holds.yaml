# A complete log whose verdict holds: the report, exit 0.
argv: [report, "{corpus}/logs/holds.jsonl", --out, "{tmp}/out"]
exit: 0
out:
  - '{tmp}/out/report.md'
  - '{tmp}/out/timeline.png'
