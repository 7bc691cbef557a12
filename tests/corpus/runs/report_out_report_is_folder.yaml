# A folder where report.md goes: said before anything is written.
argv: [report, "{corpus}/logs/holds.jsonl", --out, "{tmp}/out"]
setup:
  - {dir: "{tmp}/out/report.md"}
exit: 1
out:
  - '{tmp}/out/report.md: a folder is in the way of an output file'
