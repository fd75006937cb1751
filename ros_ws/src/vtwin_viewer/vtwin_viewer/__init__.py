"""Rerun viewer of the vessel motion digital twin: recordings to .rrd, the live viewer node, diagnosis plots as .rrd."""
