"""The bundle's `sims` executable: the same command line as `pip install`'s."""
import sys

from sims_core.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
