"""``python -m hammer_gym.train``: the command of :mod:`hammer_gym.train.cli`."""

import sys

from hammer_gym.train.cli import main

sys.exit(main())
