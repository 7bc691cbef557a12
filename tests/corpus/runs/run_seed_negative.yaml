# --seed -1.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/out", --seed, "-1"]
exit: 1
out: []
err:
  - 'skillweave run: argument --seed: must be an integer from 0 to 18446744073709551615, not -1'
