"""Layer 1, signals: signal processing on arrays (spectra, statistics, decays, lags, scatter); no vessel.

See docs/architecture.md."""
