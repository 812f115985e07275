"""`python -m megafc` runs the command line."""

from megafc.cli import main

raise SystemExit(main())
