"""Type stubs of the native module ``dfstab._dfstab`` (PyO3). Results cross as Python objects built
in Rust from the library's serde structs (``dfstab._record.Record`` instances, one class per
struct, with numpy arrays for numeric sequences) and numpy arrays; ``dfstab/__init__.py`` is the
API over them."""

from typing import Any, Callable, Dict, Optional, Tuple, List, final

from ._record import Record

import numpy as np
import numpy.typing as npt

__all__ = [
    "ConvergenceError",
    "InternalError",
    "check_work",
    "Element",
    "Core",
    "vehicle_max_q",
    "vehicle_from_toml",
    "vehicle_plant",
    "engine_branches",
    "biased_df_array",
    "report",
    "ring_core",
    "loop_attractor",
    "loop_boundaries",
    "__version__",
]

__version__: str

class ConvergenceError(RuntimeError): ...
class InternalError(RuntimeError): ...

def check_work(what: str, count: int, kind: str, bytes_each: int, force: bool = False) -> None: ...

@final
class Element:
    def __new__(cls, spec: str) -> "Element": ...
    def spec(self) -> Any: ...
    def frequency_dependent(self) -> bool: ...
    def scale(self) -> float: ...
    def df(self, amplitude: float, w: float) -> complex: ...
    def df_array(
        self, amplitude: npt.NDArray[np.float64], w: npt.NDArray[np.float64], force: bool = False
    ) -> npt.NDArray[np.complex128]: ...
    def output(self, x: npt.NDArray[np.float64], previous: float, force: bool = False) -> npt.NDArray[np.float64]: ...

def biased_df_array(
    element: List[Element],
    bias: npt.NDArray[np.float64],
    amplitude: npt.NDArray[np.float64],
    w: npt.NDArray[np.float64],
    force: bool = False,
) -> Tuple[npt.NDArray[np.complex128], npt.NDArray[np.float64]]: ...

_History = Tuple[Record, npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], List[str]]

@final
class Core:
    @staticmethod
    def lester(vehicle: str, a0: float, a1: float, xi: float, wn: float, beta_limit_deg: float) -> "Core": ...
    @staticmethod
    def siso(num: List[float], den: List[float], element: List[Element], gain_name: str, k: float) -> "Core": ...
    @staticmethod
    def state_space(
        a: List[List[float]], b: List[float], c: List[float], d: float, element: List[Element], gain_name: str, k: float
    ) -> "Core": ...
    @staticmethod
    def siso_python(num: List[float], den: List[float], obj: object, gain_name: str, k: float) -> "Core": ...
    @staticmethod
    def from_toml(path: str) -> "Core": ...
    def is_python(self) -> bool: ...
    def with_gain(self, k: float) -> "Core": ...
    def with_delay(self, tau: float) -> "Core": ...
    def with_history(
        self,
        t: Optional[List[float]] = None,
        v: Optional[List[float]] = None,
        f: Optional[Callable[[float], float]] = None,
    ) -> "Core": ...
    def margins(
        self,
        amplitude: float,
        time: Optional[Tuple[float, float, float, float, int]] = None,
        exact: Optional[Tuple[float, float, float, float]] = None,
    ) -> Any: ...
    def info(self) -> Dict[str, Any]: ...
    def linear_part(self) -> Tuple[List[float], List[float]]: ...
    def l_jw(self, w: npt.NDArray[np.float64], force: bool = False) -> npt.NDArray[np.complex128]: ...
    def limit_cycles(
        self,
        every_branch: bool,
        sigma_min: Optional[float] = None,
        sigma_max: Optional[float] = None,
        n_sigma: Optional[int] = None,
        w_min: Optional[float] = None,
        w_max: Optional[float] = None,
        n_w: Optional[int] = None,
        force: bool = False,
    ) -> Any: ...
    def linear_stability(self) -> Any: ...
    def simulate(
        self,
        t_end: float,
        theta0_deg: Optional[float],
        theta_dot0_deg_s: Optional[float],
        y_dot0: Optional[float],
        beta_init_deg: Optional[float],
        beta_dot0_deg_s: Optional[float],
        x0: Optional[List[float]],
        near_cycle: Optional[Tuple[float, float]],
        sample_dt: Optional[float],
        force: bool = False,
    ) -> _History: ...
    def orbit(
        self,
        t_end: float,
        theta0_deg: Optional[float],
        x0: Optional[List[float]],
        near_cycle: Optional[Tuple[float, float]],
        tol: float,
        rtol: float,
        force: bool = False,
    ) -> Any: ...
    def continue_orbit(
        self, start: float, stop: float, parameter: str, t_end: float, force: bool = False
    ) -> Record: ...
    def verify(self, gains: List[float], t_end: float, force: bool = False) -> List[Record]: ...
    def report(self, out: str, gain_max: Optional[float] = None) -> str: ...

def vehicle_max_q() -> Record: ...
def vehicle_from_toml(text: str) -> Record: ...
def vehicle_plant(vehicle: str) -> Tuple[List[float], List[float]]: ...
def engine_branches(xi: float, wn: float, beta_limit_deg: float, sigma: float, w: float) -> List[Record]: ...
def report(out: str, beta_limit_deg: float = 90.0, exact: bool = False, vehicle: Optional[str] = None) -> str: ...
def ring_core(blocks: List[Tuple[Any, ...]], gain_name: str, k: float) -> Core: ...
def loop_attractor(
    core: Core,
    time: float,
    transient: float,
    rtol: float,
    theta0_deg: Optional[float],
    x0: Optional[List[float]],
    near_cycle: Optional[Tuple[float, float]],
    force: bool = False,
) -> Record: ...
def loop_boundaries(core: Core, gain_max: float, exact: bool = False) -> Any: ...
