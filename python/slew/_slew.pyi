"""Type stubs of the native module (bindings/python/src/lib.rs). Every function takes and
returns JSON text; use the package's functions (slew.plan, ...) rather than these."""

from typing import List, Optional, Tuple

class NativeError(Exception):
    """args: (kind, file, field, message, exit_code, text); kind is input, not_verified, io or bug."""

def plan(scenario: str, is_path: bool, seed: int = 1, particles: Optional[int] = None,
         iterations: Optional[int] = None, deadline: Optional[float] = None) -> Tuple[str, str, str]:
    """Both stages: (plan JSON, guess JSON, start)."""
def guess(scenario: str, is_path: bool, seed: Optional[int] = None, particles: Optional[int] = None,
          iterations: Optional[int] = None, deadline: Optional[float] = None) -> str:
    """Stage one: the guess JSON."""
def refine(scenario: str, is_path: bool, guess: Optional[str] = None,
           deadline: Optional[float] = None) -> str:
    """Stage two from a guess's JSON or none: the plan JSON."""
def verify(text: str, file: str, tolerance: float = ...) -> str:
    """A guess or plan integrated again: the check's JSON."""
def table_pairs(file: str, text: str, pairs: Optional[str] = None,
                shard: Optional[str] = None) -> List[Tuple[str, str]]:
    """The pairs of a catalogue (its text) to plan, in order."""
def table_done(file: str, text: str, out: str) -> Tuple[List[Tuple[str, str]], int]:
    """The pairs a table file holds and the length of its whole lines."""
def table_header(out: str) -> str:
    """The header line of a table file named out (empty for JSON lines)."""
def table_rows(file: str, text: str, pairs: List[Tuple[str, str]], out: str, seed: int = 1,
               particles: Optional[int] = None, iterations: Optional[int] = None,
               deadline: Optional[float] = None) -> Tuple[List[str], List[str]]:
    """A batch of pairs planned: the rows as lines of out's format, and refusals."""
