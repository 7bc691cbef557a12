# A run into a folder of an earlier run: the old report, timeline and policies are gone before the new log starts.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "1"]
absent: ["{tmp}/out/policies/M9", "{tmp}/out/.tmp-0123-report.md"]
present: ["{tmp}/out/notes.md", "{tmp}/out/.tmp-mine"]
report: "Seed 3, planned duration 0:01."
setup:
  - {file: "{tmp}/out/report.md", text: "old report: holds, 14 iterations"}
  - {file: "{tmp}/out/policies/M9/stale.bin", text: "old policy"}
  - {file: "{tmp}/out/.tmp-0123-report.md", text: "a killed atomic write"}
  - {file: "{tmp}/out/notes.md", text: "the user's own file: not an output, kept"}
  - {file: "{tmp}/out/.tmp-mine", text: "not ours either"}
exit: 0
out:
  - 'report:   {tmp}/out/report.md'
  - 'timeline: {tmp}/out/timeline.png'
  - 'log:      {tmp}/out/mission.jsonl'
