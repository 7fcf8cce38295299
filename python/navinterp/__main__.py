"""`python -m navinterp` runs the command line."""

import sys

from .errors import interrupt_again_when_unraisable

sys.unraisablehook = interrupt_again_when_unraisable  # before the command line's modules load
try:
    from .cli import run
except KeyboardInterrupt:  # Ctrl-C while the command line's modules load: nothing was written yet
    sys.stderr.write("aborted\n")
    sys.exit(130)

sys.exit(run())
