"""slew: time-optimal spacecraft slews that keep sensors out of keep-out cones.

The Python face of the `slew` command line (docs/python.md). A scenario is a dict (the JSON of
a scenario file, docs/scenario-format.md) or the path of a file; a plan is a :class:`Plan`,
whose series are numpy arrays and whose :meth:`Plan.to_dict` is the plan file's JSON::

    import slew
    plan = slew.plan("fixtures/cases/case_b.json")
    print(plan.tf, plan.status, plan.feasible)      # 3.0653... converged True
    t, torque = plan.command.t, plan.command.torque  # the table a controller flies
    assert slew.verify(plan).verified

Every call that plans releases the GIL, so threads (or a thread pool) plan side by side. A
refused input raises :class:`ScenarioError`, which names the file and the field.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Any, Dict, List, NamedTuple, Optional, Union

import numpy as np

from . import _slew

__all__ = [
    "plan",
    "guess",
    "refine",
    "verify",
    "Plan",
    "Guess",
    "Command",
    "Verification",
    "SlewError",
    "ScenarioError",
    "NotVerifiedError",
    "SlewIOError",
    "InternalError",
]

Scenario = Union[Dict[str, Any], str, "os.PathLike[str]"]

#: How a scenario given as a dict is named in errors and in plans.
DICT_FILE = "<scenario dict>"


class SlewError(Exception):
    """An error of the library. ``file`` and ``field`` say where (``field`` is a path such as
    ``keep_out[1].half_angle_deg``, empty when the whole file is at fault), ``message`` what was
    expected, and ``exit_code`` is the command line's for the same error (docs: exit codes)."""

    def __init__(self, kind: str, file: str, field: str, message: str, exit_code: int, text: str):
        super().__init__(text)
        self.kind = kind
        self.file = file
        self.field = field
        self.message = message
        self.exit_code = exit_code


class ScenarioError(SlewError, ValueError):
    """The input is wrong: a scenario, guess, plan or catalogue, or an option (exit code 2)."""


class NotVerifiedError(SlewError):
    """Integrated again, a plan misses its target (exit code 3)."""


class SlewIOError(SlewError, OSError):
    """A file could not be read or written (exit code 1)."""


class InternalError(SlewError):
    """A state the library believes impossible, reported rather than crashing (exit code 1)."""


_KINDS = {
    "input": ScenarioError,
    "not_verified": NotVerifiedError,
    "io": SlewIOError,
    "bug": InternalError,
}


def _call(function, *args, **kwargs):
    """Calls the native module, turning its error into the matching exception."""
    try:
        return function(*args, **kwargs)
    except _slew.NativeError as e:
        kind = e.args[0]
        raise _KINDS.get(kind, SlewError)(*e.args) from None


def _non_finite(value: Any, at: str = "") -> Optional[str]:
    """The field path of the first number in ``value`` that is not finite."""
    if isinstance(value, float) and not math.isfinite(value):
        return at or "/"
    if isinstance(value, dict):
        for k, v in value.items():
            found = _non_finite(v, f"{at}.{k}" if at else str(k))
            if found:
                return found
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            found = _non_finite(v, f"{at}[{i}]")
            if found:
                return found
    return None


def _refused(file: str, field: str, message: str) -> ScenarioError:
    return ScenarioError("input", file, field, message, 2, f"{file}: field `{field}`: {message}")


def _scenario(scenario: Scenario):
    """(text or path, is_path) for the native module."""
    if isinstance(scenario, dict):
        bad = _non_finite(scenario)
        if bad:
            raise _refused(DICT_FILE, bad, "expected a finite number (JSON has no NaN or infinity)")
        try:
            return json.dumps(scenario), False
        except (TypeError, ValueError) as e:
            raise _refused(DICT_FILE, "", f"expected JSON data: {e}") from None
    if isinstance(scenario, (str, os.PathLike)):
        return os.fspath(scenario), True
    raise TypeError(f"a scenario is a dict or a path, not {type(scenario).__name__}")


def _array(values: Any) -> np.ndarray:
    return np.asarray(values, dtype=float)


class Command(NamedTuple):
    """A plan's command table: breakpoints ``t`` (M,) in the scenario's time unit and the
    torque ``torque`` (M, 3) at each, linear between consecutive breakpoints; a repeated time
    marks a jump (docs/output-files.md)."""

    t: np.ndarray
    torque: np.ndarray


class _Result:
    """A guess or a plan: the file's JSON, with its series as numpy arrays."""

    def __init__(self, data: Dict[str, Any]):
        self._data = data

    def to_dict(self) -> Dict[str, Any]:
        """The JSON of the file ``slew`` would write (a deep copy)."""
        return json.loads(json.dumps(self._data))

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the file (whole or not at all: a temporary beside it, then a rename)."""
        path = os.fspath(path)
        partial = os.path.join(os.path.dirname(path) or ".", "." + os.path.basename(path) + ".partial")
        with open(partial, "w") as f:
            json.dump(self._data, f, indent=2)
            f.write("\n")
        os.replace(partial, path)

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def _series(self) -> Dict[str, Any]:
        """Where the file keeps its sampled series (a guess under ``samples``)."""
        return self._data

    @property
    def tf(self) -> float:
        """The final time, in the scenario's time unit."""
        return float(self._data["tf"])

    @property
    def feasible(self) -> bool:
        """It flies: integrated, it reaches the target and keeps every constraint."""
        return bool(self._data["feasible"])

    @property
    def time_unit(self) -> str:
        return str(self._data.get("time_unit", ""))

    @property
    def t(self) -> np.ndarray:
        """Sample times (N,)."""
        return _array(self._series()["t"])

    @property
    def quaternion(self) -> np.ndarray:
        """Attitude at each sample (N, 4), scalar last, body to inertial."""
        return _array(self._series()["quaternion"])

    @property
    def rates(self) -> np.ndarray:
        """Body rates at each sample (N, 3), rad per time unit."""
        return _array(self._series()["rates"])

    @property
    def torques(self) -> np.ndarray:
        """Torques at each sample (N, 3)."""
        return _array(self._series()["torques"])

    @property
    def sensor(self) -> np.ndarray:
        """The first sensor's inertial direction at each sample (N, 3)."""
        return _array(self._series()["sensor"])


class Guess(_Result):
    """Stage one's guess (the file ``slew pso`` writes); its series are the swarm's samples."""

    def _series(self) -> Dict[str, Any]:
        return self._data["samples"]

    @property
    def status(self) -> str:
        """How the swarm ended: ``iteration_limit``, ``deadline``, ..."""
        return str(self._data["status"])

    def __repr__(self) -> str:
        return f"Guess(tf={self.tf:.6g}, feasible={self.feasible})"


class Plan(_Result):
    """Stage two's plan (the file ``slew refine`` and ``slew pipeline`` write). From
    :func:`plan`, ``guess`` is stage one's guess and ``start`` where the kept plan started
    (``guess``, ``guess route k``, ``none``, ``none, round <cone>``, ``none, the long way``)."""

    def __init__(self, data: Dict[str, Any], guess: Optional[Guess] = None, start: Optional[str] = None):
        super().__init__(data)
        self.guess = guess
        self.start = start

    @property
    def status(self) -> str:
        """Stage two's status: ``converged``, ``acceptable``, ``max_iterations``, ``stalled``,
        ``infeasible``, ``deadline``, ..."""
        return str(self._data["status"])

    @property
    def verified(self) -> bool:
        """Its command table, integrated, meets the target (0.01 deg, 1e-4 in rate)."""
        return bool(self._data["verified"])

    @property
    def route(self) -> str:
        return str(self._data.get("route", ""))

    @property
    def routes(self) -> List[Dict[str, Any]]:
        """Every start stage two tried: route, start, status, feasible, tf, elapsed_s."""
        return list(self._data.get("routes", []))

    @property
    def command(self) -> Command:
        c = self._data["command"]
        return Command(_array(c["t"]), _array(c["torque"]).reshape(-1, 3))

    @property
    def hamiltonian(self) -> np.ndarray:
        """The Hamiltonian at each sample (N,): flat at -1 on a time-optimal plan."""
        return _array(self._data["hamiltonian"])

    @property
    def costates(self) -> np.ndarray:
        """Costates at each sample (N, 7)."""
        return _array(self._data["costates"])

    def __repr__(self) -> str:
        return f"Plan(tf={self.tf:.6g}, status={self.status!r}, feasible={self.feasible})"


@dataclass(frozen=True)
class Verification:
    """A guess or plan integrated again (:func:`verify`)."""

    verified: bool
    final_attitude_error_deg: float
    final_rate_error: float
    steps: int
    target_deg: float
    target_rate: float


def plan(
    scenario: Scenario,
    *,
    seed: int = 1,
    particles: Optional[int] = None,
    iterations: Optional[int] = None,
    deadline: Optional[float] = None,
) -> Plan:
    """Plans ``scenario`` through both stages, as ``slew pipeline``: stage one (``seed``, and
    its budget over the scenario's; 100 particles x 1000 iterations where neither sets
    one), then stage two from several starts, the fastest plan
    that converges and flies kept. ``deadline`` (seconds) bounds the whole. A plan that does
    not converge or fly is returned with its status saying so, not raised."""
    text, is_path = _scenario(scenario)
    p, g, start = _call(_slew.plan, text, is_path, seed, particles, iterations, deadline)
    return Plan(json.loads(p), Guess(json.loads(g)), start)


def guess(
    scenario: Scenario,
    *,
    seed: Optional[int] = None,
    particles: Optional[int] = None,
    iterations: Optional[int] = None,
    deadline: Optional[float] = None,
) -> Guess:
    """Stage one alone, as ``slew pso`` (``seed`` defaults to the scenario's)."""
    text, is_path = _scenario(scenario)
    return Guess(json.loads(_call(_slew.guess, text, is_path, seed, particles, iterations, deadline)))


def refine(
    scenario: Scenario,
    guess: Union[Guess, Dict[str, Any], str, "os.PathLike[str]", None] = None,
    *,
    deadline: Optional[float] = None,
) -> Plan:
    """Stage two alone, as ``slew refine``: from ``guess`` (a :class:`Guess`, its dict or
    the path of a guess file) or, without one, from the eigenaxis rotation."""
    text, is_path = _scenario(scenario)
    if isinstance(guess, Guess):
        guess = guess._data
    if isinstance(guess, (str, os.PathLike)):
        with open(guess) as f:
            guess = json.load(f)
    g = json.dumps(guess) if guess is not None else None
    return Plan(json.loads(_call(_slew.refine, text, is_path, g, deadline)))


def verify(result: Union[Plan, Guess, Dict[str, Any], str, "os.PathLike[str]"], *, tolerance: Optional[float] = None) -> Verification:
    """Integrates a plan's command table (or a guess's torques) again from the embedded
    scenario, as ``slew verify``. Returns the outcome; does not raise for a miss."""
    file = "<plan>"
    if isinstance(result, _Result):
        data = result._data
    elif isinstance(result, dict):
        data = result
    else:
        file = os.fspath(result)
        with open(file) as f:
            data = json.load(f)
    args = (json.dumps(data), file) + (() if tolerance is None else (tolerance,))
    check = json.loads(_call(_slew.verify, *args))
    v = check["verification"]
    return Verification(
        verified=bool(check["verified"]),
        final_attitude_error_deg=float(v["final_attitude_error_deg"]),
        final_rate_error=float(v["final_rate_error"]),
        steps=int(v["steps"]),
        target_deg=float(check["target_deg"]),
        target_rate=float(check["target_rate"]),
    )
