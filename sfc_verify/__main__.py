"""``python -m sfc_verify`` is the ``sfc-verify`` command."""

from sfc_verify.cli import entry

entry()
