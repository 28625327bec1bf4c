"""``python -m flowlight.render``: :func:`flowlight.render.cli.main`."""

import sys

from flowlight.render.cli import main

sys.exit(main())
