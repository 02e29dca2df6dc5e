"""`python -m editor [FILE]` is `fba-studio [FILE]`."""

from editor.app import main

raise SystemExit(main())
