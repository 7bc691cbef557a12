# A second run into a folder a run is writing.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out"]
setup:
  - {lock: "{tmp}/out"}
exit: 1
out:
  - '{tmp}/out: in use by another run (pid {pid}); wait for it to end or choose another --out'
