# An empty file.
argv: [report, "{corpus}/logs/empty.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/empty.jsonl:1:1: (document): the log holds no event'
