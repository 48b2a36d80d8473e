"""gridform."""
