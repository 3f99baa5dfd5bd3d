"""``python -m studies NAME``: see studies/cli.py (and docs/studies.md)."""
import sys

from studies.cli import main

sys.exit(main())
