"""Type stubs of handeye's native module. The public API is `handeye` (``__init__.py``)."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

__version__: str

class HandeyeError(Exception):
    """Bad input or a broken set-up: what the ``handeye`` command reports and exits 2 for."""

def calibrate(
    robot_poses: Any,
    camera_poses: Any,
    *,
    setup: str = ...,
    methods: Optional[List[str]] = ...,
    pairs: str = ...,
    robust: bool = ...,
    uncertainty_draws: int = ...,
    truth: Optional[str] = ...,
) -> Dict[str, Any]: ...

def read_bag(path: str) -> Dict[str, Any]: ...

def calibrate_bag(
    path: str,
    *,
    camera_frame: str,
    target_frame: str,
    base_frame: str = ...,
    tool_frame: str = ...,
    setup: str = ...,
    methods: Optional[List[str]] = ...,
    time_offset_ms: Optional[Union[float, str]] = ...,
    uncertainty_draws: int = ...,
) -> Dict[str, Any]: ...

def urdf_chain(path: str, base_link: str, tip_link: str) -> Dict[str, Any]: ...

def urdf_forward(path: str, base_link: str, tip_link: str, joints: Any) -> Any: ...

def run(
    scenario: Any,
    *,
    trials: Optional[int] = ...,
    observer: Optional[str] = ...,
    methods: Sequence[Tuple[str, Callable[[Dict[str, Any]], Any], str]] = ...,
    seed: Optional[int] = ...,
    threads: Optional[int] = ...,
    out: Optional[str] = ...,
) -> Dict[str, Any]: ...

def sweep(
    file: str,
    *,
    out: str = ...,
    methods: Sequence[Tuple[str, Callable[[Dict[str, Any]], Any], str]] = ...,
    shard: Optional[str] = ...,
    resume: bool = ...,
) -> Dict[str, Any]: ...

def suite(
    *,
    tier: str = ...,
    files: Sequence[str] = ...,
    only: Sequence[str] = ...,
    methods: Sequence[Tuple[str, Callable[[Dict[str, Any]], Any], str]] = ...,
    out: str = ...,
    suite_dir: Optional[str] = ...,
) -> Dict[str, Any]: ...

def plan(
    scenario: Any = ...,
    *,
    stations: Optional[int] = ...,
    candidates: Optional[int] = ...,
    objective: Optional[str] = ...,
    order: bool = ...,
    target_mm: Optional[float] = ...,
    target_deg: Optional[float] = ...,
    out: str = ...,
) -> Dict[str, Any]: ...

def render(
    scenario: Any = ...,
    *,
    station: int = ...,
    read_noise_dn: Optional[float] = ...,
    blur_px: Optional[float] = ...,
    full_well_e: Optional[float] = ...,
    seed: int = ...,
    bit_depth: Optional[int] = ...,
) -> Dict[str, Any]: ...

def call_overhead(
    function: Callable[[Dict[str, Any]], Any],
    command: List[str],
    trials_and_rounds: Tuple[int, int],
) -> Tuple[Tuple[List[float], List[float], List[float], List[float]], int]: ...
