"""`python -m ros2cli_lite ...` runs the `ros2` command."""
import sys

from ros2cli_lite.cli import main

sys.exit(main())
