"""Type stubs of the native module `vscpid._vscpid` (use the `vscpid` package)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_State = Union[npt.ArrayLike, List[float]]

class Scenario:
    """A complete, validated simulation scenario (docs/scenarios.md)."""

    @staticmethod
    def builtin(name: str) -> Scenario: ...
    @staticmethod
    def builtin_names() -> List[str]: ...
    @staticmethod
    def from_toml(text: str) -> Scenario: ...
    @staticmethod
    def from_file(path: _Path) -> Scenario: ...
    @staticmethod
    def from_dict(d: Dict[str, Any]) -> Scenario: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> Dict[str, Any]:
    """See `vscpid.tune`."""
    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def sample_rate_hz(self) -> float: ...
    @property
    def controller_names(self) -> List[str]: ...
    def reference(self, times_s: npt.NDArray[np.float64]) -> Dict[str, npt.NDArray[np.float64]]:
        """`position_m`, `velocity_m_s`, `acceleration_m_s2`, `jerk_m_s3` at `times_s` (s)."""
    def __eq__(self, other: object) -> bool: ...

def dict_to_toml(d: Dict[str, Any]) -> str: ...
def run_scenario(
    scenario: Scenario,
) -> List[Tuple[str, str, Optional[Dict[str, Any]], Dict[str, npt.NDArray[np.float64]]]]: ...

class ControlOutput:
    """One update's output; `u` and the terms in controller units (mm of spool by default)."""

    u: float
    pd_term: float
    integral_term: float
    switching_term: float
    equivalent_term: float
    s: float
    """The sliding surface (m/s²)."""
    saturated: bool
    fault: Optional[str]

class _Law:
    def __init__(self, **settings: Any) -> None: ...
    def update(
        self,
        dt: float,
        reference_position: float,
        reference_velocity: float,
        reference_acceleration: float,
        reference_jerk: float,
        position: float,
        velocity: float,
        acceleration: float,
    ) -> ControlOutput:
        """One sample of `dt` s; positions in m, velocities m/s, accelerations m/s², jerk m/s³."""
    def reset(self) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def config(self) -> Dict[str, Any]:
    """See `vscpid.tune`."""

class Pid(_Law): ...
class Vspid(_Law): ...
class Vscpid(_Law): ...
class Smc(_Law): ...

class _Model:
    def __init__(self, **spec: Any) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def spec(self) -> Dict[str, Any]:
    """See `vscpid.tune`."""
    def derivatives(
        self,
        t: float,
        x: _State,
        spool_command_m: float,
        load_force_n: float = 0.0,
        load_force_rate_n_per_s: float = 0.0,
    ) -> npt.NDArray[np.float64]: ...
    def outputs(
        self,
        x: _State,
        spool_command_m: float = 0.0,
        load_force_n: float = 0.0,
        load_force_rate_n_per_s: float = 0.0,
    ) -> Dict[str, Optional[float]]: ...
    def rest_state(self, position_m: float = 0.0, load_force_n: float = 0.0) -> npt.NDArray[np.float64]: ...
    def step(
        self,
        x: _State,
        dt: float,
        spool_command_m: float,
        load_force_n: float = 0.0,
        load_force_rate_n_per_s: float = 0.0,
        substeps: int = 1,
        t_s: float = 0.0,
    ) -> npt.NDArray[np.float64]: ...

class PaperModel(_Model): ...
class TwoChamberModel(_Model): ...

def simd_info() -> Tuple[str, str, int, List[str]]: ...
def robustness_study_toml() -> str: ...
def montecarlo_into(
    text: str,
    what: str,
    base_dir: Optional[str],
    out_dir: _Path,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    threads: int = 0,
    shard: Optional[str] = None,
) -> Tuple[int, int]: ...
def merge(dirs: List[_Path], out_dir: _Path) -> None: ...
def stability(scenario: Scenario) -> Dict[str, Any]:
    """See `vscpid.tune`."""
def reproduce_paper(out_dir: Optional[str] = None, duration_s: Optional[float] = None) -> Dict[str, Any]:
    """See `vscpid.tune`."""
def claim_map_table(
    runs: int = 160,
    seed: int = 1,
    axes: Optional[List[str]] = None,
    search_passes: int = 2,
    duration_s: Optional[float] = None,
) -> Tuple[List[str], List[List[str]], str]: ...

def identify_records(
    scenario: Scenario,
    data: List[Any],
    validate: List[Any],
    fit: List[str],
    bounds: Dict[str, Tuple[float, float]],
    start: Dict[str, float],
    starts: int,
    seed: int,
    input: str,
    noise: Dict[str, float],
    anchor_interval_s: float,
    columns: List[str],
    threads: Optional[int],
) -> Dict[str, Any]:
    """Each record: a CSV path or `(name, [(column, values), ...])`; see `vscpid.identify`."""
def excite_record(
    scenario: Scenario,
    kind: str,
    duration_s: float,
    amplitude: float,
    rate_hz: float,
    seed: int,
    noise_position_m: float,
    noise_pressure_pa: float,
    reference_file: str,
) -> Dict[str, Any]:
    """See `vscpid.excite`."""

def tune_controller(
    scenario: Scenario,
    keys: List[str],
    controller: Optional[str],
    bounds: Dict[str, Tuple[float, float]],
    metric: str,
    aggregate: str,
    plants: int,
    out_of_sample: int,
    seed: int,
    evaluations: int,
    study: Optional[str],
    identified: List[Tuple[str, float, float]],
    fit_csv: Optional[str],
    limits: Dict[str, float],
    ignore: List[str],
    required_fraction: float,
    threads: Optional[int],
) -> Dict[str, Any]:
    """See `vscpid.tune`."""

def analyze_scenario(
    scenario: Scenario,
    position_m: float,
    spool_opening_m: float,
    stroke_points: int,
    gain_margin_db: float,
    phase_margin_deg: float,
    convergence: bool,
) -> Dict[str, Any]:
    """See `vscpid.analyze`."""
