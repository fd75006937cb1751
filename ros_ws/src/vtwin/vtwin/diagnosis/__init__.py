"""Layer 5, diagnosis: what the twin left out, from recordings (locate, effects, fit, report).

See docs/architecture.md."""
