# A report into a folder a run is writing.
argv: [report, "{corpus}/logs/holds.jsonl", --out, "{tmp}/out"]
setup:
  - {lock: "{tmp}/out"}
exit: 1
out:
  - '{tmp}/out: in use by another run (pid {pid}); wait for it to end or choose another --out'
