# A line cut short in the middle of the file is not a torn end: the log is corrupt.
argv: [report, "{corpus}/logs/corrupt_middle.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/corrupt_middle.jsonl:41:10: (line): not JSON: Unterminated string starting at'
