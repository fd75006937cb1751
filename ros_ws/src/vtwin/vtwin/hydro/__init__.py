"""Layer 2, hydro: the vessel and its hydrodynamics (file, hull, mesh, hydrostatics, BEM, databases, waves).

See docs/architecture.md."""
