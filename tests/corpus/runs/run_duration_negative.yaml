# --duration -5.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "-5"]
exit: 1
out: []
err:
  - 'skillweave run: argument --duration: must be a finite number of seconds > 0, not -5.0'
