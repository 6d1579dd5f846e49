"""Run `python -m quad_identification` (see quad_identification.cli)."""
import sys

from .cli import main

sys.exit(main())
