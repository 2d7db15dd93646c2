"""``python -m hgar_fc``: the same as the ``hgar-fc`` command (``hgar_fc.cli.main``)."""

from __future__ import annotations

import sys

from hgar_fc.cli import main

if __name__ == "__main__":
    sys.exit(main())
