"""``python -m gridform`` runs the command line."""

from gridform.cli import entry

raise SystemExit(entry())
