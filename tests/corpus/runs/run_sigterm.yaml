# SIGTERM: as Ctrl-C, exit 143.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "3000"]
report: "**Incomplete:** interrupted at {mss} of the planned 50:00 by SIGTERM; this report covers the mission until then."
process:
  signal: SIGTERM
exit: 143
out:
  - '{scenario}: interrupted at {mss} by SIGTERM; the report says so'
  - 'report:   {tmp}/out/report.md'
  - 'timeline: {tmp}/out/timeline.png'
  - 'log:      {tmp}/out/mission.jsonl'
