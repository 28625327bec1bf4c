import sys

from flowlight.apps.view import main

sys.exit(main())
