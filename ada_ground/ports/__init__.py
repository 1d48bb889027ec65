"""Adapters between the sans-I/O link cores and the world: pyserial ports and URL handlers.

- ``sim://`` (:mod:`ada_ground.ports.protocol_sim`): a simulated agent behind a paced
  byte pipe, in this process;
- :mod:`ada_ground.ports.faulty`: any port put through the fault model (``?faults=``);
- :mod:`ada_ground.ports.runner`: an agent endpoint stepped in real time x speed;
- :mod:`ada_ground.ports.serve`: the same on TCP and a pty (``sim serve``);
- :mod:`ada_ground.ports.flash`: the agent's flash as a file;
- :mod:`ada_ground.ports.endpoints`: which agent runs behind a simulated port.

This is the one place where the link meets the simulator. Importing this package
registers the ``sim://`` handler with pyserial (``serial.protocol_handler_packages``).
"""

import serial

if "ada_ground.ports" not in serial.protocol_handler_packages:
    serial.protocol_handler_packages.append("ada_ground.ports")
