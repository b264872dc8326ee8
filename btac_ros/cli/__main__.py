"""``python -m btac_ros.cli``: the ``btac`` command."""
import sys

from btac_ros.cli import main

sys.exit(main())
