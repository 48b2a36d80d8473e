"""``python -m gridform`` runs the command line."""

from gridform.cli import main

raise SystemExit(main())
