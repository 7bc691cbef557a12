# Ctrl-C: the team stops at the next tick, the report says so, exit 130.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "3000"]
report: "**Incomplete:** interrupted at {mss} of the planned 50:00 by SIGINT; this report covers the mission until then."
process:
  signal: SIGINT
exit: 130
out:
  - '{scenario}: interrupted at {mss} by SIGINT; the report says so'
  - 'report:   {tmp}/out/report.md'
  - 'timeline: {tmp}/out/timeline.png'
  - 'log:      {tmp}/out/mission.jsonl'
