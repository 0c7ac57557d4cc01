"""``python -m assc_verify.cli``: the ``assc-verify`` command."""

import sys

from assc_verify.cli.app import main

sys.exit(main())
