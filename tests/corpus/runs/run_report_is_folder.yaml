# A folder where report.md goes: said before the run, not after it.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out"]
setup:
  - {dir: "{tmp}/out/report.md"}
exit: 1
out:
  - '{tmp}/out/report.md: a folder is in the way of an output file'
