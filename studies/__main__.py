"""``python -m studies NAME``: see studies/cli.py (and docs/studies.md)."""
import sys

from studies.cli import main

# The guard matters under `python -m mpi4py.futures -m studies`: worker ranks
# import this module (as __worker__/__mp_main__) and must not run a study.
if __name__ == "__main__":
    sys.exit(main())
