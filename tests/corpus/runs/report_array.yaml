# JSON, but not an event.
argv: [report, "{corpus}/logs/array.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/array.jsonl:1:1: (line): not an event: a JSON array, expected an object'
