# One line in Latin-1.
argv: [report, "{corpus}/logs/not_utf8.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/not_utf8.jsonl:6:183: (line): not UTF-8 text'
