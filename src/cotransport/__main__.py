"""`python -m cotransport` is `cotransport`."""

import sys

from cotransport.cli import main

sys.exit(main())
