"""`python -m muscles.faces.generator [OUT.npz]` regenerates the built-in default face."""

import sys

from muscles.faces.generator.build import main

sys.exit(main())
