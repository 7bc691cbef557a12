# A binary file.
argv: [report, "{corpus}/logs/binary.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/binary.jsonl:1:1: (document): binary data, not a mission log'
