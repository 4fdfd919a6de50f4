"""Sub-commands of `trenchnav`, discovered by `app.cli` (one module each)."""
