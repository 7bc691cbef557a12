# --duration nan.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --duration, "nan"]
exit: 1
out: []
err:
  - 'skillweave run: argument --duration: must be a finite number of seconds > 0, not nan'
