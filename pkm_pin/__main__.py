"""``python -m pkm_pin``: the ``pkm-pin`` command line (see :mod:`pkm_pin.cli`)."""

import sys

from pkm_pin.cli import main

sys.exit(main())
