"""Type stubs of the extension module (the public API is re-exported by ``mmp``)."""

from typing import Any, Callable, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

class GridData:
    def __init__(
        self,
        feature_names: Sequence[str],
        connectivity: int,
        features: Sequence[np.ndarray],
        paths: Sequence[Sequence[npt.NDArray[np.int64]]],
        blocked: Sequence[Optional[npt.NDArray[np.bool_]]],
        weights: Sequence[float],
        true_costs: Sequence[Optional[npt.NDArray[np.float64]]],
        waypoints: Sequence[Sequence[npt.NDArray[np.int64]]],
    ) -> None: ...
    def save(self, path: str) -> None: ...
    @property
    def feature_names(self) -> List[str]: ...
    @property
    def n_maps(self) -> int: ...
    @property
    def n_examples(self) -> int: ...
    def features(self, k: int) -> npt.NDArray[np.float32]: ...
    def paths(self, k: int) -> List[npt.NDArray[np.int64]]: ...

class TabularData:
    @staticmethod
    def from_json(json: str, origin: str) -> "TabularData": ...
    def save(self, path: str) -> None: ...
    @property
    def n_examples(self) -> int: ...
    def shape(self, k: int) -> Tuple[int, int, int]: ...

class GraphData:
    def __init__(
        self,
        feature_names: Sequence[str],
        edges: Sequence[npt.NDArray[np.int64]],
        features: Sequence[npt.NDArray[np.float64]],
        n_nodes: Sequence[Optional[int]],
        coords: Sequence[Optional[npt.NDArray[np.float64]]],
        routes: Sequence[Sequence[Sequence[int]]],
        route_edges: Sequence[Sequence[Sequence[int]]],
        weights: Sequence[float],
        true_costs: Sequence[Optional[npt.NDArray[np.float64]]],
    ) -> None: ...
    def save(self, path: str) -> None: ...
    @property
    def feature_names(self) -> List[str]: ...
    @property
    def n_graphs(self) -> int: ...
    @property
    def n_examples(self) -> int: ...
    def shape(self, k: int) -> Tuple[int, int]: ...
    def edges(self, k: int) -> npt.NDArray[np.int64]: ...
    def features(self, k: int) -> npt.NDArray[np.float64]: ...
    def coords(self, k: int) -> Optional[npt.NDArray[np.float64]]: ...
    def routes(self, k: int) -> List[List[int]]: ...
    def route_edges(self, k: int) -> List[List[int]]: ...

class Model:
    """A learned cost (grid, graph) or reward (tabular) model; the file format of ``mmp train``."""

    @staticmethod
    def linear(kind: str, feature_names: Sequence[str], weights: Sequence[float], bias: float = 0.0) -> "Model":
        """A hand-written linear model: ``kind`` "grid" or "graph" (cost bias + weights·φ) or
        "tabular" (reward weights·f)."""
    def edge_costs(self, dataset: Any, graph_index: Optional[int] = None) -> npt.NDArray[np.float64]: ...
    def plan_route(
        self, dataset: Any, start: int, goal: int, graph_index: Optional[int] = None
    ) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], float]: ...
    def evaluate_routes(self, dataset: Any) -> dict: ...

    @staticmethod
    def load(path: str) -> "Model": ...
    def save(self, path: str) -> None: ...
    @property
    def weights(self) -> npt.NDArray[np.float64]: ...
    @property
    def bias(self) -> float:
        """Grid models: the constant b of the cost b + w·φ(x) per cell (≥ loss scale + ε, so
        every loss-augmented cost stays positive); LEARCH: the log-cost's constant; tabular
        models: 0 (their reward is F w)."""
    @property
    def cost_floor(self) -> Optional[float]:
        """Linear grid and graph models trained with ``signed_weights=True``: the least cost
        of a cell or edge, c = max(cost_floor, b + w·φ); ``None`` otherwise."""
    @property
    def feature_names(self) -> List[str]: ...
    @property
    def kind(self) -> str: ...
    @property
    def algorithm(self) -> str: ...
    @property
    def lam(self) -> float:
        """The λ of λ/2‖w‖² the model was trained with (given, or chosen: see
        ``lambda_choice``)."""
    @property
    def lambda_choice(self) -> Optional[str]: ...
    @property
    def objective(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def is_learch(self) -> bool: ...
    @property
    def report(self) -> dict: ...
    def cost_map(self, features: npt.ArrayLike, blocked: Optional[npt.ArrayLike] = None) -> npt.NDArray[np.float64]: ...
    def reward(self, features: Any) -> Any:
        """An (n, d) feature array: the reward per row (tabular models F w; grid models minus
        the cost, −(b + F w), or −max(cost_floor, b + F w) with a floor). A dataset: a list of arrays, one per example or map, as
        ``mmp reward`` writes them."""
    def plan(
        self,
        features: npt.ArrayLike,
        start: Sequence[int],
        goal: Sequence[int],
        blocked: Optional[npt.ArrayLike] = None,
    ) -> Tuple[npt.NDArray[np.int64], float]: ...

def read_dataset(path: str) -> "GridData | TabularData | GraphData": ...
def generate_graph(nodes: int, routes: int, test_routes: int, seed: int) -> Tuple[GraphData, GraphData]: ...
def shortest_route(
    edges: npt.NDArray[np.int64], costs: npt.NDArray[np.float64], start: int, goal: int, n_nodes: Optional[int] = None
) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], float]: ...
class Graph:
    def __init__(self, edges: npt.NDArray[np.int64], n_nodes: Optional[int] = None) -> None: ...
    @property
    def n_nodes(self) -> int: ...
    @property
    def n_edges(self) -> int: ...
    def distances(self, costs: npt.NDArray[np.float64], source: int) -> npt.NDArray[np.float64]: ...
    def distances_to(self, costs: npt.NDArray[np.float64], target: int) -> npt.NDArray[np.float64]: ...
    def shortest_route(
        self, costs: npt.NDArray[np.float64], start: int, goal: int
    ) -> Tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], float]: ...

class Config:
    def __init__(
        self,
        algo: str = "bundle",
        lam: Optional[float] = None,
        loss: Optional[str] = None,
        loss_scale: Optional[float] = None,
        iterations: Optional[int] = None,
        horizon: Optional[int] = None,
        tolerance: Optional[float] = None,
        threads: Optional[int] = None,
        seed: Optional[int] = None,
        step: Optional[str] = None,
        mode: Optional[str] = None,
        select: bool = False,
        signed_weights: Optional[bool] = None,
    ) -> None: ...
    @property
    def iterations(self) -> int: ...

def train(
    dataset: Any,
    config: Config,
    callback: Optional[Callable[[dict], Any]] = None,
    checkpoint: Optional[str] = None,
    checkpoint_every: int = 10,
    resume: Optional[str] = None,
) -> Model: ...

class Header:
    @staticmethod
    def read(path: str) -> "Header": ...
    @staticmethod
    def of(dataset: Any) -> "Header": ...
    @property
    def kind(self) -> str: ...
    @property
    def examples_per_part(self) -> List[int]: ...
    def split(self, n: int) -> List[Tuple[int, int]]: ...
    def check(self, config: Config) -> None: ...

class Shard:
    @staticmethod
    def read(path: str, start: int, end: int, first_example: int, config: Config) -> "Shard": ...
    @staticmethod
    def of(part: Any, start: int, end: int, first_example: int, config: Config) -> "Shard": ...
    @property
    def n_examples(self) -> int: ...
    def constants(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def plan(
        self, w: npt.NDArray[np.float64]
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def policy_gaps(self, model: Model) -> List[Tuple[float, float, float]]: ...

def dagger_py(
    dataset: Any,
    test: Optional[Any] = None,
    rounds: int = 5,
    every: int = 8,
    config: Optional[Config] = None,
    baseline: bool = True,
    seed: int = 1,
    callback: Optional[Callable[[dict], Any]] = None,
    queries: str = "fresh",
    candidates: Optional[int] = None,
) -> Tuple[Model, List[dict]]: ...
def coactive_py(
    dataset: Any,
    rounds: int = 200,
    window: int = 16,
    step: float = 0.1,
    seed: int = 1,
    callback: Optional[Callable[[dict], Any]] = None,
    test: Optional[Any] = None,
    normalized: bool = False,
    averaged: bool = True,
    signed_weights: bool = False,
) -> Tuple[Model, List[dict]]: ...
def dataset_part(dataset: Any, start: int, end: int) -> Any: ...
def train_remote_py(
    header: Header,
    weights: npt.NDArray[np.float64],
    counts: npt.NDArray[np.float64],
    config: Config,
    plan: Callable[[npt.NDArray[np.float64]], Any],
    gaps: Callable[[Model], Any],
    callback: Optional[Callable[[dict], Any]] = None,
    checkpoint: Optional[str] = None,
    checkpoint_every: int = 10,
    resume: Optional[str] = None,
    label: str = "<distributed>",
) -> Model: ...
def plan(
    cost_map: npt.NDArray[np.float64],
    start: Tuple[int, int],
    goal: Tuple[int, int],
    blocked: Optional[npt.NDArray[np.bool_]] = None,
    connectivity: int = 8,
) -> Tuple[npt.NDArray[np.int64], float]: ...
def solve(
    transitions: npt.NDArray[np.float64],
    reward: npt.NDArray[np.float64],
    discount: float,
    terminals: Optional[npt.NDArray[np.int64]] = None,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]: ...
def generate_nav(
    size: int, maps: int, paths: int, test_maps: int, seed: int, expert: str, noise: float
) -> Tuple[GridData, GridData]: ...
