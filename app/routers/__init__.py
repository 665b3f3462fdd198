"""One router per resource: health and config, missions, runs, the static UI and vendor files."""
