"""The ``rotorlab`` command line with the example plug-ins registered.

A scenario file names a plug-in by its ``type``, and the registry knows only the plug-ins
whose modules have been imported; the ``rotorlab`` command imports rotorlab's own. This
script imports the three example modules and then hands its arguments to
``rotorlab.cli.main``, so any subcommand works with them:

    python docs/examples/run_with_plugins.py run docs/examples/pd_ramp_drag.toml --no-plots
"""

from __future__ import annotations

import linear_drag  # noqa: F401  (importing a plug-in's module registers it)
import pd_hover_controller  # noqa: F401
import ramp_reference  # noqa: F401
from rotorlab.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
