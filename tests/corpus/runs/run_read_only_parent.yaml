# An --out that would have to be created in a folder the user may not write.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/ro/out"]
setup:
  - {dir: "{tmp}/ro", mode: "555"}
process:
  user: unprivileged
exit: 1
out:
  - '{tmp}/ro/out: cannot be created: no write permission on {tmp}/ro'
