# --out at a file.
argv: [run, "{scenario}", --quiet, --out, "{tmp}/file"]
setup:
  - {file: "{tmp}/file"}
exit: 1
out:
  - '{tmp}/file: is a file, not a folder'
