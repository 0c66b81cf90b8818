"""``python -m parallel_lqr`` runs the command line."""

from parallel_lqr.cli import main

raise SystemExit(main())
