"""Generated plans: where to look, how to get there, which scan points to choose, and backups."""
