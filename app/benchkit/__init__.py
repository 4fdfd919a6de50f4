"""Shared building blocks for the benches in `app/benches/` (kept outside it: every module there is a bench)."""
