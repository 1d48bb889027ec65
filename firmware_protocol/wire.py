"""The serial wire under the MAVLink profile (SPEC.md "MAVLink profile").

ADA's USB serial ignores the baud rate; a real UART or radio runs 8N1 at
``DEFAULT_BAUD``. Kept apart from :mod:`firmware_protocol.mavlink` so the command line
can show its defaults without loading the MAVLink dialect.
"""

DEFAULT_BAUD = 115200  # 8N1: 10 bits on the wire per byte
BITS_PER_BYTE = 10
