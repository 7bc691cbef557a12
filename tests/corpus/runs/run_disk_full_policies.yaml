# The disk fills up when the first policy is stored: one line naming that file; the log so far is kept.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "40"]
keep: "{tmp}/out/mission.jsonl"
process:
  fsize: 3000
exit: 1
out:
  - '{tmp}/out/policies/{any}: cannot write: File too large'
