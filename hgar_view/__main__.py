"""``python -m hgar_view``: the ``hgar-view`` command."""

import sys

from hgar_view.cli import main

sys.exit(main())
