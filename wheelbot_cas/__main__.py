import sys

from wheelbot_cas.cli import main

sys.exit(main())
