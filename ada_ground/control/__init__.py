"""THE control law of ADA (paper eqs. 4, 6, 7, 11, 13) and the published firmware's arithmetic.

Public entry points: :func:`ada_ground.control.replay.replay` (the law over logged depth),
:func:`ada_ground.control.loop.control_loop` (one 40 Hz loop, numba), the personalities
in :mod:`ada_ground.control.personality`.
"""

from ada_ground.control._cache import purge_stale_cache as _purge

_purge()
