"""``python -m sfc_verify`` is the ``sfc-verify`` command."""

import sys

from sfc_verify.cli import main

sys.exit(main())
