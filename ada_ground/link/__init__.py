"""The MAVLink link: sans-I/O cores (Session, Responder, ops) and their adapters.

Importing this package registers the ``sim://`` URL handler with pyserial
(``serial.protocol_handler_packages``), so ``serial.serial_for_url("sim://...")`` works.
"""

import serial

if "ada_ground.link" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("ada_ground.link")
