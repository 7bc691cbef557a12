# --out inside a file.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/file/out"]
setup:
  - {file: "{tmp}/file"}
exit: 1
out:
  - '{tmp}/file/out: cannot be created: {tmp}/file is a file'
