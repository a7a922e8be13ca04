"""Typed stubs of the ``ispkit`` package (numbers in the command line's units)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ArrayLike = Union[Sequence[float], npt.NDArray[Any]]
ScenarioValue = Union[bool, int, float, str, List[Any], Dict[str, Any]]

class ScenarioError(ValueError):
    """A scenario that does not parse or validate; the message names the file, line and key."""

class DataError(ValueError):
    """Data that cannot be used: a CSV file, a log column or an array (not finite, of the wrong length)."""

class FitError(ValueError):
    """An identification that cannot be set up or does not converge."""

class SimulationError(ValueError):
    """A simulation that cannot be run (a campaign's thread pool)."""

class Scenario:
    """A validated scenario: the platform, the carrier, the controller and the experiments."""

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Scenario:
        """Reads and validates a scenario file; its relative files are resolved from its folder."""
    @staticmethod
    def from_toml(text: str, base_dir: Union[str, PathLike[str]] = ".") -> Scenario:
        """Parses and validates a scenario from TOML text; relative files are resolved from ``base_dir``."""
    @staticmethod
    def paper_platform() -> Scenario:
        """The built-in paper platform (the one ``ispkit reproduce`` runs)."""
    @staticmethod
    def default() -> Scenario:
        """The default scenario (``ispkit scenario default``)."""
    def __getitem__(self, key: str) -> ScenarioValue:
        """The value of a key path such as ``"controller.mrac.b0"`` (tables as dicts)."""
    def __setitem__(self, key: str, value: ScenarioValue) -> None:
        """Sets a key path and validates the scenario (``ScenarioError`` naming the key if invalid)."""
    def to_toml(self) -> str:
        """The scenario as TOML, every key."""
    def copy(self) -> Scenario:
        """A copy of this scenario."""
    @property
    def name(self) -> str:
        """The scenario's name."""
    @property
    def base_dir(self) -> str:
        """The folder its relative files are resolved from."""

class RunResult:
    """What a campaign (or a shard of one) gave: the content of ``ispkit run --json``."""

    @property
    def isolation_percent(self) -> float:
        """Mean isolation over the experiments, % (Eq. (1))."""
    @property
    def isolation_std(self) -> float:
        """Sample standard deviation of the isolation, percentage points."""
    @property
    def rms_percent(self) -> float:
        """Mean RMS ratio, %."""
    @property
    def scenario(self) -> str:
        """The scenario's name."""
    @property
    def base_seed(self) -> int:
        """The campaign's base seed."""
    @property
    def total_experiments(self) -> int:
        """Experiments in the whole campaign."""
    @property
    def shard(self) -> Tuple[int, int]:
        """The shard ``(index, count)``; ``(0, 1)`` for a whole campaign."""
    @property
    def fingerprint(self) -> Optional[str]:
        """The scenario's fingerprint (shards of one campaign share it)."""
    @property
    def experiments(self) -> List[Dict[str, Any]]:
        """Each experiment: ``index``, ``seed``, ``isolation_percent``, ``rms_percent``, ..."""
    def to_dict(self) -> Dict[str, Any]:
        """The whole result: the content of ``ispkit run --json``."""
    def to_json(self) -> str:
        """The text ``ispkit run --json`` prints (without its final newline)."""
    @staticmethod
    def from_json(text: str) -> RunResult:
        """Reads a result back from ``to_json`` or a ``summary.json``."""

class Controller:
    """A scenario's whole controller (velocity loop, NFFCS, MRAC, observer, supervisor), at rest."""

    def __init__(self, scenario: Scenario) -> None: ...
    def run(self, log: Mapping[str, ArrayLike]) -> Dict[str, FloatArray]:
        """Runs the controller on a log of columns (``w1``, ``w2``, ``theta2``; for the MRAC
        ``theta_e``, ``theta_E``, ``w2A``; optional ``w_obs``), as ``ispkit replay controller``;
        returns ``k``, ``v``, ``u``, ``ff``, ``w_obs``, ``s0``, ``fallback``, ``status``."""
    def step(
        self,
        w1: float,
        w2: float,
        theta2: float,
        theta_e: float = 0.0,
        theta_E: float = 0.0,
        w2A: float = 0.0,
        w_obs: Optional[float] = None,
    ) -> Dict[str, Union[float, int]]:
        """Runs one period; returns ``k``, ``v``, ``u``, ``ff``, ``w_obs``, ``s0``, ``fallback``, ``status``."""
    def reset(self) -> None:
        """Returns the controller to rest, as built."""
    @property
    def periods(self) -> int:
        """Periods run since it was built or reset."""

def run(
    scenario: Scenario,
    experiments: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
) -> RunResult:
    """A seeded campaign (or its shard ``(i, n)``), as ``ispkit run``; releases the GIL.

    A diverged experiment does not raise: its ``diverged_at_s`` and ``diverged_state`` say
    when and how (the command line exits with code 3 after printing the same summary)."""

def merge(parts: Sequence[RunResult]) -> RunResult:
    """Joins the shards of one campaign, as ``ispkit merge``."""

def simulate(scenario: Scenario, experiment: int = 0, seed: Optional[int] = None) -> Dict[str, FloatArray]:
    """One experiment's recorded signals: the columns of ``ispkit run --out``'s CSV files."""

def sweep(
    scenario: Scenario,
    keys: Mapping[str, ArrayLike],
    experiments: Optional[int] = None,
    threads: Optional[int] = None,
    frame: bool = False,
) -> Any:
    """Isolation against numeric keys, as ``ispkit sweep``: a list of row dicts, or a DataFrame with ``frame=True``."""

def identify(
    model: str,
    input: ArrayLike,
    output: ArrayLike,
    ts: Optional[float] = None,
    input_gain: float = 1.0,
    output_kind: str = "velocity",
    friction: str = "stribeck",
    asymmetric: bool = False,
    objective: str = "segmented",
    segment: int = 50,
    optimizer: str = "local",
    seed: int = 1,
    intervals: str = "bias-aware",
    bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
    model_file: Optional[Union[str, PathLike[str]]] = None,
) -> Dict[str, Any]:
    """A fit (``"rigid-body"`` or ``"first-order-pm"``), as ``ispkit identify --json``;
    ``model_file`` writes a rigid-body fit's compensator model (``identify --out``'s ``model.toml``)."""

def reproduce(quick: bool = False, platform: Optional[Scenario] = None, threads: Optional[int] = None) -> Dict[str, Any]:
    """The paper's procedure, as ``ispkit reproduce --json`` (no report written)."""
