import sys

from sarathi_core.cli.main import main

sys.exit(main())
