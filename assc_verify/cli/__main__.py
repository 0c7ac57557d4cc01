"""``python -m assc_verify.cli``: the ``assc-verify`` command."""

import sys

from assc_verify.cli.app import main

if __name__ == "__main__":
    sys.exit(main())
