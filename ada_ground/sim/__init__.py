"""The simulated ADA: plant, waves, actuator, firmware emulation, SimAgent, batch, plans."""

import ada_ground.control  # noqa: F401  (drops stale numba caches before any kernel loads)
