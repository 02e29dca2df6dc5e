"""The `fba` command line: codec commands (info, encode, decode) and face commands (face, pose, render)."""
