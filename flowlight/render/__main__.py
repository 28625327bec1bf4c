import sys

from flowlight.render import main

sys.exit(main())
