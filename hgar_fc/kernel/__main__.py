"""``python -m hgar_fc.kernel build|status``: build the kernel cache, or print its state."""

import sys

from hgar_fc.kernel import main

sys.exit(main())
