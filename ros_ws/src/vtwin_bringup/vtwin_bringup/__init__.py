"""The top of the stack: the ``vtwin`` command line and ``vtwin up``, which start the nodes of
``vessel_sim`` and ``motion_monitor`` together.  Nothing imports it (``docs/architecture.md``)."""
