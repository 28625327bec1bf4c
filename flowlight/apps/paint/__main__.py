import sys

from flowlight.apps.paint import main

sys.exit(main())
