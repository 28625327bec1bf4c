"""Launch the classroom paint-walls demo: ``python demos/paint.py [SCENE] [options]``.

The app itself is :mod:`flowlight.apps.paint` (inside the package, so that an installed wheel
has it as ``flowlight paint``); this file only forwards its arguments. Run it with
flowlight importable (installed, or ``PYTHONPATH`` at the checkout). See docs/paint.md.
"""

import sys

from flowlight.apps.paint import main

if __name__ == "__main__":
    sys.exit(main())
