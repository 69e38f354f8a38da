"""Type stubs of tcpcal's native module (see the docstrings at run time)."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, PathLike[str]]
_Array = npt.ArrayLike
_F64 = npt.NDArray[np.float64]
_Labels = Union[str, int, Sequence[Union[str, int]]]
_BallRadius = Union[float, Mapping[str, float], None]

class TcpcalError(Exception):
    """Base class of every tcpcal error; the message is the CLI's."""

class FileError(TcpcalError):
    path: str
    action: str

class InputError(TcpcalError):
    file: Optional[str]
    line: Optional[int]
    column: Optional[str]

class ConfigError(TcpcalError):
    file: str
    key: Optional[str]

class UsageError(TcpcalError):
    flag: str
    argument: str

class DegenerateError(TcpcalError):
    stylus: Optional[str]
    group: Optional[str]
    line: Optional[int]

class NotConvergedError(TcpcalError):
    solver: str
    iterations: int
    stylus: Optional[str]
    group: Optional[str]
    line: Optional[int]

class PoseError(TcpcalError):
    pose: str

class CancelledError(TcpcalError): ...

class TouchLog:
    """A touch log (SI inside), its touches stored group after group."""

    @staticmethod
    def read(
        path: _Path,
        *,
        controller: Optional[str] = None,
        columns: Optional[Mapping[str, str]] = None,
        ignore_columns: Optional[Sequence[str]] = None,
    ) -> TouchLog: ...
    @staticmethod
    def from_arrays(
        stylus: _Labels,
        group: _Labels,
        *,
        position_mm: Optional[_Array] = None,
        position_m: Optional[_Array] = None,
        rotation: Optional[_Array] = None,
        orientation: Optional[_Array] = None,
        orientation_format: str = "abc",
        joints_deg: Optional[_Array] = None,
        joints_rad: Optional[_Array] = None,
        kind: Optional[_Labels] = None,
        station: Optional[_Labels] = None,
        sphere_radius_mm: Optional[float] = None,
        ball_radius_mm: _BallRadius = None,
        source: Optional[_Path] = None,
    ) -> TouchLog: ...
    def __len__(self) -> int: ...
    @property
    def source(self) -> str: ...
    @property
    def styli(self) -> list[str]: ...
    @property
    def stations(self) -> list[str]: ...
    @property
    def sphere_radius_mm(self) -> Optional[float]: ...
    @property
    def ball_radius_mm(self) -> dict[str, Optional[float]]: ...
    @property
    def line(self) -> npt.NDArray[np.uint64]: ...
    @property
    def stylus(self) -> list[str]: ...
    @property
    def group(self) -> list[str]: ...
    @property
    def station(self) -> list[str]: ...
    @property
    def kind(self) -> list[str]: ...
    @property
    def position_mm(self) -> _F64: ...
    @property
    def position_m(self) -> _F64: ...
    @property
    def rotation(self) -> _F64: ...
    def orientation(self, format: str = "abc") -> _F64: ...
    @property
    def joints_deg(self) -> Optional[_F64]: ...
    @property
    def joints_rad(self) -> Optional[_F64]: ...
    def write(self, path: _Path) -> None: ...

class Calibration:
    """TCPs (mm, flange frame), uncertainties and diagnostics of one calibration."""

    @property
    def method(self) -> str: ...
    @property
    def styli(self) -> list[str]: ...
    @property
    def tcp_mm(self) -> _F64: ...
    @property
    def tcp_m(self) -> _F64: ...
    @property
    def std_mm(self) -> _F64: ...
    @property
    def covariance_mm2(self) -> _F64: ...
    @property
    def rms_residual_mm(self) -> _F64: ...
    @property
    def sphere_center_mm(self) -> Optional[_F64]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def consistency(self) -> list[Optional[dict[str, Any]]]: ...
    def tcp(self, stylus: Optional[str] = None) -> _F64: ...
    def residuals(self, stylus: Optional[str] = None) -> dict[str, Any]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_json(self) -> str: ...

class Robot:
    """A six-axis robot's nominal model."""

    @staticmethod
    def load(urdf: _Path) -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def joint_limits_deg(self) -> _F64: ...
    def fk(
        self, *, joints_deg: Optional[_Array] = None, joints_rad: Optional[_Array] = None
    ) -> tuple[_F64, _F64]: ...
    def ik(
        self,
        *,
        position_mm: Optional[_Array] = None,
        position_m: Optional[_Array] = None,
        rotation: Optional[_Array] = None,
        abc_deg: Optional[_Array] = None,
        seed_deg: Optional[_Array] = None,
        seed_rad: Optional[_Array] = None,
    ) -> tuple[_F64, str]: ...

def read_touch_log(
    path: _Path,
    *,
    controller: Optional[str] = None,
    columns: Optional[Mapping[str, str]] = None,
    ignore_columns: Optional[Sequence[str]] = None,
) -> TouchLog: ...
def calibrate(
    log: TouchLog,
    *,
    method: str = "joint",
    sphere_fit: str = "algebraic",
    radius: Literal["auto", "free", "nominal"] = "auto",
    sphere_radius_mm: Optional[float] = None,
    ball_radius_mm: _BallRadius = None,
    point_sigma_mm: Optional[float] = None,
    robust: bool = False,
    exclude: Optional[Sequence[int]] = None,
) -> Calibration: ...
def run_study(
    scenario_path: _Path,
    *,
    trials: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    out: Optional[_Path] = None,
) -> dict[str, Any]: ...
def identify(
    log: TouchLog, robot: Robot, *, radius: Literal["free", "nominal"] = "free"
) -> dict[str, Any]: ...
