"""``python -m bistable_robot.cli``: the console script (:func:`bistable_robot.cli.main`)."""

import sys

from bistable_robot.cli import main

if __name__ == "__main__":
    sys.exit(main())
