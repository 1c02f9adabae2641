"""``python -m scmdao.cli``: the ``scmdao`` command."""

import sys

from scmdao.cli import main

sys.exit(main())
