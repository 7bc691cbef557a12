# A run killed in the middle of writing a line: the torn line is skipped and counted.
argv: [report, "{corpus}/logs/torn.jsonl", --out, "{tmp}/out"]
exit: 3
out:
  - '{corpus}/logs/torn.jsonl: 1 torn line at the end skipped (a write cut short)'
  - '{corpus}/logs/torn.jsonl: the log ends at 0:39 without a verdict: interrupted, or still running'
  - '{tmp}/out/report.md'
  - '{tmp}/out/timeline.png'
