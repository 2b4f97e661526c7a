"""handeye from Python: run hand-eye calibration scenarios, calibrate your own poses, and test
your own method, a Python function, in process next to the built-in ones.

Frames and units are handeye's: ``T_a_b`` (``a_from_b``) is the pose of frame b in frame a,
4x4 homogeneous matrices in metres; quaternions are (w, x, y, z). Errors are
:class:`HandeyeError`, with the message the ``handeye`` command prints (the file, line and key
where there are some).

>>> import handeye
>>> result = handeye.run({"name": "first", "trials": 4, "observer": "analytic"})
>>> result.trials
4
>>> bool(np.median(result.metric("park-martin", "base_cam_rot_deg")) < 0.05)
True
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from ._handeye import HandeyeError, __version__
from ._handeye import calibrate as _calibrate
from ._handeye import calibrate_bag as _calibrate_bag
from ._handeye import read_bag as _read_bag
from ._handeye import urdf_chain as _urdf_chain
from ._handeye import urdf_forward as _urdf_forward
from ._handeye import plan as _plan
from ._handeye import render as _render
from ._handeye import run as _run
from ._handeye import suite as _suite
from ._handeye import sweep as _sweep

__all__ = [
    "HandeyeError",
    "Method",
    "RunResult",
    "__version__",
    "calibrate",
    "calibrate_bag",
    "plan",
    "read_bag",
    "render",
    "run",
    "suite",
    "sweep",
    "urdf_chain",
    "urdf_forward",
]

Scenario = Union[str, "os.PathLike[str]", Mapping[str, Any]]
"""A scenario: the path of a scenario file, or a dict of its keys (TOML's tables as dicts)."""

Request = Dict[str, Any]
"""A trial's request, as protocol version 1 (docs/external.md) writes it, with its numbers as
numpy arrays and each station's ``points`` as a table of columns (``points["left_px"]`` is
``(M, 2)``, ``points["id"]`` ``(M,)``)."""

Answer = Mapping[str, Any]
"""A method's answer, as protocol version 1 reads it: eye-to-hand ``base_from_cam`` and
``flange_from_target`` (eye-in-hand ``flange_from_cam`` and ``base_from_target``), 4x4 arrays or
nested lists, with an optional 12x12 ``covariance``; or ``{"error": "why"}``."""


@dataclass(frozen=True)
class Method:
    """A Python function as a hand-eye method of a run: ``function(request) -> answer``.

    ``stations`` is the station set it is given: ``"spread"`` (the AX=XB methods' stations) or
    ``"seed"`` (the seed protocol's, with their roles in ``request["seed_roles"]``). A bare
    function in :func:`run`'s ``methods`` is ``Method(function)``.

    >>> Method(lambda request: {"error": "not yet"}, stations="seed").stations
    'seed'
    """

    function: Callable[[Request], Answer]
    stations: str = "spread"


class RunResult:
    """The result of :func:`run`: every trial's metrics as numpy arrays, the summary and the
    report files.

    Attributes: ``name``, ``setup`` (``"eye-to-hand"`` or ``"eye-in-hand"``), ``observer``,
    ``seed``, ``cameras``, ``trials`` (how many), ``passed`` (every threshold held),
    ``methods`` (names, in the run's order), ``metrics`` (``metrics[method][metric]``: one value
    per trial, NaN where the method failed or the metric has none; the metric names are
    ``summary.json``'s, e.g. ``base_cam_rot_deg``), ``runtime_ms[method]``, ``errors[method]``
    (each trial's failure message or ``None``), ``stations_lost`` (per trial), ``summary``
    (``summary.json``'s object) and ``report`` (the files written, by name, such as
    ``report["report_md"]``; ``None`` without ``out``).
    """

    def __init__(self, raw: Dict[str, Any]):
        self.name: str = raw["name"]
        self.setup: str = raw["setup"]
        self.observer: str = raw["observer"]
        self.seed: int = raw["seed"]
        self.cameras: int = raw["cameras"]
        self.trials: int = raw["trials"]
        self.passed: bool = raw["passed"]
        per_trial = raw["per_trial"]
        self.methods: List[str] = per_trial["methods"]
        self.metrics: Dict[str, Dict[str, np.ndarray]] = per_trial["metrics"]
        self.runtime_ms: Dict[str, np.ndarray] = per_trial["runtime_ms"]
        self.errors: Dict[str, List[Optional[str]]] = per_trial["errors"]
        self.stations_lost: np.ndarray = per_trial["stations_lost"]
        self.summary: Dict[str, Any] = raw["summary"]
        self.report: Optional[Dict[str, Any]] = raw["report"]

    def metric(self, method: str, metric: str) -> np.ndarray:
        """One metric of one method, a value per trial (NaN where there is none)."""
        try:
            return self.metrics[method][metric]
        except KeyError:
            known = self.metrics.get(method)
            what = (f"metric {metric!r}; the metrics are {', '.join(known)}" if known is not None
                    else f"method {method!r}; the methods are {', '.join(self.methods)}")
            raise KeyError(f"no {what}") from None

    def to_pandas(self):
        """Every trial of every method as a pandas DataFrame: one row per (method, trial), a
        column per metric, ``runtime_ms`` and ``error``. Needs pandas installed."""
        import pandas as pd

        frames = []
        for method in self.methods:
            columns = {"method": method, "trial": np.arange(self.trials)}
            columns.update(self.metrics[method])
            columns["runtime_ms"] = self.runtime_ms[method]
            columns["error"] = self.errors[method]
            frames.append(pd.DataFrame(columns))
        return pd.concat(frames, ignore_index=True)

    def __repr__(self) -> str:
        state = "passed" if self.passed else "failed"
        return (f"<handeye.RunResult {self.name!r}: {self.trials} trials, "
                f"{len(self.methods)} methods, {self.setup}, {self.observer}, {state}>")


def run(
    scenario: Scenario,
    *,
    trials: Optional[int] = None,
    observer: Optional[str] = None,
    methods: Optional[Mapping[str, Union[Callable[[Request], Answer], Method]]] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> RunResult:
    """Runs a scenario's trials, as ``handeye run`` does, and returns every trial's metrics.

    ``scenario`` is a scenario file's path or a dict of its keys. ``trials``, ``observer``
    (``"rendered"`` or ``"analytic"``) and ``seed`` override the scenario's. ``methods`` adds
    Python methods by name, beside the scenario's own: each a function taking a trial's
    request (:data:`Request`) and returning its answer (:data:`Answer`), or a :class:`Method`.
    They run in process on the run's worker threads (``threads``, default one per core), each
    holding the interpreter only for its call; results do not depend on the thread count.
    With ``out``, the report is written into ``out/<name>/`` as ``handeye run --out`` writes it.

    >>> result = run({"name": "tiny", "trials": 2, "observer": "analytic",
    ...               "methods": ["park-martin"]})
    >>> result.methods
    ['park-martin']
    """
    raw = _run(scenario, trials=trials, observer=observer, methods=_methods(methods), seed=seed,
               threads=threads, out=None if out is None else os.fspath(out))
    return RunResult(raw)


Methods = Optional[Mapping[str, Union[Callable[[Request], Answer], Method]]]
"""Python methods by name: each a function from a request to an answer, or a Method."""


def _methods(methods: Methods):
    """`methods` as the native module takes them: (name, function, stations)."""
    added = []
    for name, method in (methods or {}).items():
        if not isinstance(method, Method):
            method = Method(method)
        added.append((name, method.function, method.stations))
    return added


def sweep(
    file: Union[str, "os.PathLike[str]"],
    *,
    out: Union[str, "os.PathLike[str]"] = "out",
    methods: Methods = None,
    shard: Optional[str] = None,
    resume: bool = False,
) -> Dict[str, Any]:
    """Runs a sweep file's cells, as ``handeye sweep`` does, into ``out/<name>/``, with
    ``methods`` (Python methods by name, as :func:`run` takes them) in every cell.

    ``shard`` (``"I/N"``) runs one shard into ``shard-I-of-N/``; ``resume`` finishes an
    interrupted sweep. Returns a dict: ``dir``, ``cells`` (each cell's record: its axis values
    and every method's medians, ``cells.jsonl``'s objects, docs/schemas/sweep-cell.v1),
    ``summary`` (``summary.json``'s object; ``None`` for a shard) and ``files`` (the files
    written, by name: ``files["report_md"]``, ``files["cells_csv"]``, ...).
    """
    return _sweep(os.fspath(file), out=os.fspath(out), methods=_methods(methods), shard=shard,
                  resume=resume)


def suite(
    *,
    tier: str = "standard",
    files: Sequence[Union[str, "os.PathLike[str]"]] = (),
    only: Sequence[str] = (),
    methods: Methods = None,
    out: Union[str, "os.PathLike[str]"] = "out/suite",
    suite_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> Dict[str, Any]:
    """Runs the standard suite's ``tier`` (``"smoke"``, ``"standard"`` or ``"full"``), as
    ``handeye suite`` does, into ``out``: every track, every method, one leaderboard.

    ``files`` are scenario files whose external methods join; ``methods`` are Python methods
    by name (as :func:`run` takes them), each in every track; ``only`` keeps just the named
    built-in and joining methods; ``suite_dir`` runs another suite version's definitions.
    Returns a dict: ``leaderboard`` (``leaderboard.json``'s object, docs/schemas/leaderboard.v1:
    the ranking and every track's scores) and ``files`` (by name).
    """
    return _suite(tier=tier, files=[os.fspath(f) for f in files], only=list(only),
                  methods=_methods(methods), out=os.fspath(out),
                  suite_dir=None if suite_dir is None else os.fspath(suite_dir))


def calibrate(
    robot_poses: Any,
    camera_poses: Any,
    *,
    setup: str = "eye-to-hand",
    methods: Optional[List[str]] = None,
    pairs: str = "all",
    robust: bool = False,
    uncertainty_draws: Optional[int] = None,
    truth: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> Dict[str, Any]:
    """Calibrates your own pose data with every pose method (or ``methods``), as
    ``handeye calibrate --output json`` does, and returns its object as a dict
    (docs/schemas/calibrate.v1.schema.json): ``results`` (each method's answer, uncertainty,
    errors against ``truth`` and warnings), ``noise``, ``inputs`` and ``warnings``.

    ``robot_poses`` are the flange poses in the robot base (``T_base_flange``) and
    ``camera_poses`` the board poses in the camera (``T_cam_target``), paired by index: ``(N, 4,
    4)`` arrays, or ``(N, 7)`` rows of px, py, pz (metres), qw, qx, qy, qz as the pose files
    hold them (then the answer equals ``handeye calibrate``'s on such a file bit for bit).
    ``setup`` is ``"eye-to-hand"`` or ``"eye-in-hand"``; ``pairs`` ``"all"`` or
    ``"consecutive"``; ``robust`` rejects outlier stations first; ``uncertainty_draws``
    bootstrap draws give each pose method's uncertainty (default 200, as the command's; 0:
    none); ``truth`` is a ground-truth file (KinHEC's JSON).

    >>> import numpy as np
    >>> identity = np.tile(np.eye(4), (3, 1, 1))
    >>> calibrate(identity, identity)
    Traceback (most recent call last):
    ...
    handeye.HandeyeError: only 3 pose pairs; need at least 4
    """
    options = {} if uncertainty_draws is None else {"uncertainty_draws": uncertainty_draws}
    return _calibrate(robot_poses, camera_poses, setup=setup, methods=methods, pairs=pairs,
                      robust=robust, truth=None if truth is None else os.fspath(truth), **options)


def read_bag(path: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """Every transform on ``/tf`` and ``/tf_static`` of a ROS 2 bag (its folder, or its
    ``.db3`` or ``.mcap`` file; sqlite3 or MCAP storage), in bag-time order, exactly as
    recorded: ``stamp_ns`` and ``bag_time_ns`` (int64 nanoseconds), ``parent`` and ``child``
    (frame names), ``translation`` ``(N, 3)`` in metres, ``rotation_xyzw`` ``(N, 4)`` in ROS's
    order x, y, z, w, and ``static`` (on ``/tf_static``).

    >>> read_bag("no-such.bag")
    Traceback (most recent call last):
    ...
    handeye.HandeyeError: no-such.bag: no such file or folder
    """
    return _read_bag(os.fspath(path))


def calibrate_bag(
    path: Union[str, "os.PathLike[str]"],
    *,
    camera_frame: str,
    target_frame: str,
    base_frame: str = "base_link",
    tool_frame: str = "tool0",
    setup: str = "eye-to-hand",
    methods: Optional[List[str]] = None,
    time_offset_ms: Optional[Union[float, str]] = None,
    uncertainty_draws: Optional[int] = None,
) -> Dict[str, Any]:
    """Calibrates the session a ROS 2 bag recorded, as ``handeye calibrate --bag`` does, and
    returns the same object as :func:`calibrate`. The robot's pose is the tool in the base
    (``base_frame`` to ``tool_frame``), the camera's the target in the camera
    (``camera_frame`` to ``target_frame``), each chained through the tf tree; each camera stamp
    is paired with the robot's pose at that instant, or ``time_offset_ms`` later on the
    camera's clock (a number, or ``"estimate"`` to estimate it from the motion).
    """
    options = {} if uncertainty_draws is None else {"uncertainty_draws": uncertainty_draws}
    return _calibrate_bag(os.fspath(path), camera_frame=camera_frame, target_frame=target_frame,
                          base_frame=base_frame, tool_frame=tool_frame, setup=setup,
                          methods=methods, time_offset_ms=time_offset_ms, **options)


def urdf_chain(path: Union[str, "os.PathLike[str]"], base_link: str,
               tip_link: str) -> Dict[str, Any]:
    """The serial chain of a URDF arm from ``base_link`` to ``tip_link``, as the simulator
    reads it: its moving joints' ``names``, ``kinds`` (``"revolute"``, ``"continuous"``,
    ``"prismatic"``; fixed joints are folded into the next joint's origin) and ``limits``
    (``(n, 2)``, radians or metres). xacro files are refused with the command that expands them.

    >>> urdf_chain("no-such.urdf", "base_link", "tool0")
    Traceback (most recent call last):
    ...
    handeye.HandeyeError: no-such.urdf: No such file or directory (os error 2)
    """
    return _urdf_chain(os.fspath(path), base_link, tip_link)


def urdf_forward(path: Union[str, "os.PathLike[str]"], base_link: str, tip_link: str,
                 joints: Any) -> np.ndarray:
    """Forward kinematics of a URDF arm: ``T_base_tip`` (the tip link's frame in the base
    link's, metres) at each row of ``joints`` (``(N, n)``, radians and metres, in
    :func:`urdf_chain`'s order), as an ``(N, 4, 4)`` array."""
    return _urdf_forward(os.fspath(path), base_link, tip_link, joints)


def _scenario_argument(scenario: Optional[Scenario]):
    """A path as the native module takes it; a dict as it is."""
    if scenario is None or isinstance(scenario, Mapping):
        return scenario
    return os.fspath(scenario)


def plan(
    scenario: Optional[Scenario] = None,
    *,
    stations: Optional[int] = None,
    candidates: Optional[int] = None,
    objective: Optional[str] = None,
    order: bool = False,
    target_mm: Optional[float] = None,
    target_deg: Optional[float] = None,
    out: Union[str, "os.PathLike[str]"] = "out/plan",
) -> Dict[str, Any]:
    """Chooses a scenario's spread stations (``None``: the reference set-up's) to minimise the
    Cramer-Rao bound of the camera's unknown, as ``handeye plan`` does, and writes the plan into
    ``out``.

    ``stations`` of them, or with ``target_mm`` / ``target_deg`` the fewest that reach that
    1-sigma bound; ``objective`` is ``"translation"``, ``"rotation"`` or ``"both"``; ``order``
    orders them so that every prefix is a good plan. Returns a dict: ``reached`` (the target is
    met; ``handeye plan``'s exit code 0), ``plan`` (``plan.json``'s object: the stations' joints
    and flange poses and the predicted 1-sigma errors; ``None`` where no plan reaches the
    target) and ``files``.

    >>> p = plan({"name": "p", "protocol": {"plan_candidates": 60}}, stations=6,
    ...          out=__import__("tempfile").mkdtemp())
    >>> p["reached"], len(p["plan"]["stations"])
    (True, 6)
    """
    return _plan(_scenario_argument(scenario), stations=stations, candidates=candidates,
                 objective=objective, order=order, target_mm=target_mm, target_deg=target_deg,
                 out=os.fspath(out))


def render(
    scenario: Optional[Scenario] = None,
    *,
    station: int = 0,
    read_noise_dn: Optional[float] = None,
    blur_px: Optional[float] = None,
    full_well_e: Optional[float] = None,
    seed: int = 1,
    bit_depth: Optional[int] = None,
) -> Dict[str, Any]:
    """Renders one station of a scenario (``None``: the reference set-up) with wgpu, as
    ``handeye render`` does, and returns its images with the ground truth.

    ``station`` 0-12 are the seed protocol's (0 its home), then trial 0's spread stations; the
    noise options replace the scenario's ``[image_noise]`` keys, ``seed`` seeds the noise.
    Returns a dict: ``left`` and ``right`` (``None`` with one camera), ``(height, width)``
    arrays of the samples (uint8 for 8-bit samples, uint16 otherwise), ``bit_depth``, ``truth``
    (``truth.json``'s object, docs/schemas/render-truth.v1: the poses and each board point's
    true pixels) and ``adapter`` (the graphics adapter that drew it).
    """
    return _render(_scenario_argument(scenario), station=station, read_noise_dn=read_noise_dn,
                   blur_px=blur_px, full_well_e=full_well_e, seed=seed, bit_depth=bit_depth)
