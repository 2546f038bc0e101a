import sys

from orchestrator.cli.commands import main

sys.exit(main())
