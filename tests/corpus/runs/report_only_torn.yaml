# Killed while writing the very first line: nothing to report.
argv: [report, "{corpus}/logs/only_torn.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/only_torn.jsonl:1:1: (document): the log holds no event (only 1 torn line)'
