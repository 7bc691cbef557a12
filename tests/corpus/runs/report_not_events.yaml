# JSON lines that are not events, each for its own reason; every one is listed.
argv: [report, "{corpus}/logs/not_events.jsonl", --out, "{tmp}/out"]
exit: 1
out:
  - '{corpus}/logs/not_events.jsonl:2:1: time: missing: every event has a time'
  - '{corpus}/logs/not_events.jsonl:3:1: time: must be a finite number, not "0:40"'
  - '{corpus}/logs/not_events.jsonl:4:1: time: must be a finite number, not NaN'
  - '{corpus}/logs/not_events.jsonl:5:1: kind: must be a non-empty text, not ""'
  - '{corpus}/logs/not_events.jsonl:6:1: source: must be a text, not 7'
  - '{corpus}/logs/not_events.jsonl:7:1: data: must be an object, not a JSON array'
  - '{corpus}/logs/not_events.jsonl:8:1: (line): not an event: a JSON text, expected an object'
  - '{corpus}/logs/not_events.jsonl:9:1: (line): not an event: a JSON null, expected an object'
