# A log that does not exist.
argv: [report, "{tmp}/nothing.jsonl"]
exit: 1
out:
  - '{tmp}/nothing.jsonl:1:1: (document): no such mission log'
