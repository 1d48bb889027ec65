"""The MAVLink link, sans-I/O: codec, ground Session, agent Responder, operations, faults.

Nothing here owns a port, a thread, a clock or a file, and nothing here knows the
simulator: the adapters that do live in :mod:`ada_ground.ports`.
"""
