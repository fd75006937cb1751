"""Layer 4, ops: seakeeping criteria, operability prediction, limits, the rolling-window monitor, its advice.

See docs/architecture.md."""
