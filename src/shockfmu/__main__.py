"""``python -m shockfmu ...``: the ``shockfmu`` command (:func:`shockfmu.cli.main`)."""

import sys

from shockfmu.cli import main

if __name__ == "__main__":
    sys.exit(main())
