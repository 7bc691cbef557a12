# Only blank lines.
argv: [report, "{corpus}/logs/blank_lines.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/blank_lines.jsonl:1:1: (document): the log holds no event'
