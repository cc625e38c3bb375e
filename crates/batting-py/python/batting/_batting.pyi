"""Type stubs of the compiled module ``batting._batting`` (re-exported by ``batting``)."""

import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: A built-in scenario name, a path to a .toml/.json scenario file, or a dict with its keys.
ScenarioArg = Union[str, "os.PathLike[str]", Dict[str, Any]]
#: An object state: {"position": [x, y], "angle": θ, "velocity": [vx, vy], "angular_velocity": ω}.
StateDict = Dict[str, Any]

def plan(scenario: Optional[ScenarioArg] = None) -> Dict[str, Any]:
    """Plan a scenario (default "paper-ellipse"); the dict of ``batting plan --json``."""

def impact(case: Dict[str, Any]) -> Dict[str, Any]:
    """One impact; ``case`` and the result are the JSON of ``batting impact --json``."""

def scenarios() -> Dict[str, str]:
    """The built-in scenarios: name -> one-line description."""

def scenario(scenario: Optional[ScenarioArg] = None) -> Dict[str, Any]:
    """A scenario's file tree as a dict (None values take the defaults)."""

def trials(
    object: Optional[str] = None,
    *,
    scenario: Optional[str] = None,
    n: int = 100,
    seed: int = 1,
    policy: str = "replan",
    noise: Union[str, float, None] = None,
    drag: str = "on",
    tracking: str = "dynamics",
    latency: float = 0.0052,
    prediction: str = "estimator",
    compensate_drag: bool = False,
    edge_contacts: bool = False,
    friction: float = 0.0,
    world: str = "lab",
    aim: str = "estimated",
    replan_during_swing: bool = True,
    threads: Optional[int] = None,
) -> Dict[str, Any]:
    """``batting trials --json`` plus ``per_trial``: numpy arrays by trace key."""

class Camera:
    """The camera model (pinhole with lens distortion); settings keys as in ``batting trials``."""

    def __init__(self, settings: Optional[Dict[str, Any]] = None) -> None: ...
    @property
    def settings(self) -> Dict[str, Any]: ...
    def project(self, point: Sequence[float]) -> Tuple[float, float]:
        """World point (m) -> distorted pixel (px)."""
    def unproject(self, pixel: Sequence[float]) -> Tuple[float, float]:
        """Distorted pixel (px) -> world point (m) in the plane of flight."""
    def in_image(self, pixel: Sequence[float]) -> bool: ...
    def frame_times(self, start: float, end: float) -> npt.NDArray[np.float64]:
        """Capture times k / frame_rate in [start, end] (s)."""

class Ekf:
    """The extended Kalman filter over (x, y, v_x, v_y, θ, ω)."""

    def __init__(
        self,
        scenario: Optional[ScenarioArg] = None,
        *,
        camera: Optional[Union[Camera, Dict[str, Any]]] = None,
        ekf: Optional[Dict[str, Any]] = None,
        drag: Optional[float] = None,
        track_angle: Optional[bool] = None,
    ) -> None: ...
    def push(
        self, t: float, pixel: Sequence[float], marker_angle: Optional[float] = None
    ) -> None:
        """Take a frame: capture time (s), distorted pixel (px), marker angle (rad)."""
    @property
    def frames(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def initialised(self) -> bool: ...
    @property
    def converged(self) -> bool: ...
    @property
    def track_angle(self) -> bool: ...
    @property
    def state(self) -> Optional[StateDict]: ...
    @property
    def mean(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def covariance(self) -> Optional[npt.NDArray[np.float64]]: ...
    def predict(
        self, t: float
    ) -> Optional[Tuple[StateDict, npt.NDArray[np.float64]]]: ...

class Planner:
    """Algorithm 1 of a scenario for a user's own loop."""

    def __init__(self, scenario: Optional[ScenarioArg] = None) -> None: ...
    def plan(
        self, state: Optional[StateDict] = None, now: Optional[float] = None
    ) -> Dict[str, Any]:
        """Plan for an object in ``state`` at ``now`` (s); the ``batting plan --json`` dict."""
    def replan(self, state: StateDict, now: float) -> Dict[str, Any]:
        """Plan again from a new estimate, after the last plan."""
    @property
    def last_plan(self) -> Optional[Dict[str, Any]]: ...
    @property
    def scenario(self) -> str: ...
    @property
    def target(self) -> Tuple[float, float]: ...
