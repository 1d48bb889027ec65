"""Test helpers that are not product: :class:`~ada_ground.testing.pair.SessionPair` (two
link cores over an in-memory wire) and the misbehaving agent of the fault tests."""
