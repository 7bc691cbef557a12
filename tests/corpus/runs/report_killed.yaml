# A run killed with SIGKILL between two events: no verdict at the end.
argv: [report, "{corpus}/logs/killed.jsonl", --out, "{tmp}/out"]
exit: 3
out:
  - '{corpus}/logs/killed.jsonl: the log ends at 0:39 without a verdict: interrupted, or still running'
  - '{tmp}/out/report.md'
  - '{tmp}/out/timeline.png'
