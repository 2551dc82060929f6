"""Driving the robot: the host protocol, boards (a simulated one in Python, the firmware
in simavr, a real one on a serial port), the driver and execution with an intent log.

- :mod:`crplan.hardware.protocol`  -- frames, CRC16, the reliable link (both sides)
- :mod:`crplan.hardware.faults`    -- fault specifications for the simulated boards
- :mod:`crplan.hardware.sim_board` -- the pure-Python board (``sim://`` ports)
- :mod:`crplan.hardware.ports`     -- ports by URL
- :mod:`crplan.hardware.driver`    -- the host's driver of a board
- :mod:`crplan.hardware.execution` -- plans to activations, execution, reconciliation
"""
