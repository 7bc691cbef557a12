# A folder the user may not write.
argv: [report, "{corpus}/logs/holds.jsonl", --out, "{tmp}/ro"]
setup:
  - {dir: "{tmp}/ro", mode: "555"}
process:
  user: unprivileged
exit: 1
out:
  - '{tmp}/ro: cannot be written: no write permission on {tmp}/ro'
