"""tcpcal: touch-probe TCP calibration for six-axis robots.

The bindings of the tcpcal Rust library (the same code as the ``tcpcal`` CLI): read a
touch log or build one from arrays, calibrate it, run a Monte Carlo study, identify a
robot, compute forward and inverse kinematics. Units are in the argument names (``_mm``,
``_deg``; ``_m`` and ``_rad`` where ROS users bring SI). Every error is a
:class:`TcpcalError` subclass whose message is the CLI's.
"""

from ._tcpcal import (
    Calibration,
    CancelledError,
    ConfigError,
    DegenerateError,
    FileError,
    InputError,
    NotConvergedError,
    PoseError,
    Robot,
    TcpcalError,
    TouchLog,
    UsageError,
    __version__,
    calibrate,
    identify,
    read_touch_log,
    run_study,
)

__all__ = [
    "Calibration",
    "CancelledError",
    "ConfigError",
    "DegenerateError",
    "FileError",
    "InputError",
    "NotConvergedError",
    "PoseError",
    "Robot",
    "TcpcalError",
    "TouchLog",
    "UsageError",
    "__version__",
    "calibrate",
    "identify",
    "read_touch_log",
    "run_study",
]
