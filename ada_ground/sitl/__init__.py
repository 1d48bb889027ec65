"""The firmware core (firmware/) built for the host and driven in lockstep with the simulator.

``build.py`` compiles the C++ core and its host HAL into a shared library (cached);
``lockstep.py`` is the simulator's side of one loop (plant, sensor counts, rack);
``agent.py`` is :class:`SitlAgent`, the agent endpoint a port adapter drives.
"""
