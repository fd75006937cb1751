"""Layer 0, base: errors, strict JSON, the sea-state setting, worker processes. Imports no other layer.

See docs/architecture.md."""
