"""`python -m muscles.cli ARGS` is `fba ARGS`."""

import sys

from muscles.cli.main import main

sys.exit(main())
