import sys

from flowlight.cli import main

sys.exit(main())
