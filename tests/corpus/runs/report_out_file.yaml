# --out at a file.
argv: [report, "{corpus}/logs/holds.jsonl", --out, "{tmp}/file"]
setup:
  - {file: "{tmp}/file"}
exit: 1
out:
  - '{tmp}/file: is a file, not a folder'
