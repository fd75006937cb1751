"""An independent truth generator for the diagnosis: recordings the twin did not make.

``vtwin diagnose`` must hold on recordings made by code that shares nothing with the twin (issue 14).
This package makes such recordings, and imports nothing from ``vtwin`` or ``vessel_sim`` (checked by
``tests/test_truthgen.py``).  Every step is its own:

* hull and hydrostatics: prismatic hulls (box, box with bilge radius) from their section, panelled by
  :mod:`truthgen.hull` (not ``vtwin.hydro.mesh``); closed-form hydrostatics;
* coefficients: capytaine on that mesh with the *direct* (potential) boundary integral equation and
  capytaine's own lid, on a frequency grid of its own (the twin: its own mesh, the indirect equation, its
  lid placement and grid);
* equations of motion: sway, heave and roll in beam seas (the hull is fore-aft symmetric, so that is
  exact), the Cummins equation with the retardation kernel *convolved directly* and integrated by the
  Newmark average-acceleration rule at a step of its own (the twin: a fitted state-space radiation model
  and RK4); wave trials by the same integrator, the excitation summed from the components;
* sensors: an IMU model (rigid-body kinematics, a 2nd-order Butterworth anti-alias filter at 0.4 of the
  sample rate, noise, bias, quantisation), pose and wave probes of its own, at 10, 20 or 50 Hz;
* recordings written by ``rosbags`` directly, in the ``recording/1`` layout (docs/ros.md), headings
  stated ``coming_from``, decays held before release;
* model-basin campaigns (``--basin``): regular beam waves around the roll resonance, several probes away
  from the model, records Froude-scaled to model scale (``--scale``) with ``/trial scale`` stated.

What it conceals is in :mod:`truthgen.campaign` (one effect per campaign, or none).
"""
