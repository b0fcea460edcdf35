"""``python -m labriform`` runs the command line (Ctrl-C during start-up: one line, exit 130)."""
import sys

try:
    from .cli import main
except KeyboardInterrupt:  # pragma: no cover - interrupted while importing
    print("labriform: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
