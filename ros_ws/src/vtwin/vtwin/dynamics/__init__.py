"""Layer 3, dynamics: motions (frequency-domain RAOs, the time-domain twin, relative motion, leg impact).

See docs/architecture.md."""
