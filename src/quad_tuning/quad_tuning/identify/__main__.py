"""Run `python -m quad_tuning.identify` (see quad_tuning.identify.cli)."""
import sys

from .cli import main

sys.exit(main())
