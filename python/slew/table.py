"""A catalogue's slew-time table on a Dask cluster: ``python -m slew.table``.

The same table as ``slew table`` (the same pairs, shards, rows and file formats: the native
module writes each line), planned as one Dask task per batch of pairs::

    python -m slew.table CATALOGUE --scheduler tcp://HOST:8786 --out table.csv
    python -m slew.table CATALOGUE --local 2 --out table.csv      # a LocalCluster here

Rows are appended in the pair list's order as batches finish (a batch that finishes early
waits for those before it), so the file is the CLI's row for row apart from ``plan_s``, and a
run killed at any point resumes like the CLI's: the pairs in the file are not planned again,
and a cut last line is dropped. Workers need ``slew`` installed (the same version); they get
the catalogue's text, not its path, so they need no shared file system.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import List, Optional, Sequence, Tuple

from . import _call, _slew

Pair = Tuple[str, str]


def plan_batch(
    file: str,
    text: str,
    pairs: List[Pair],
    out: str,
    seed: int,
    particles: Optional[int],
    iterations: Optional[int],
    deadline: Optional[float],
) -> Tuple[List[str], List[str]]:
    """One task: the batch's rows, as lines of ``out``'s format, and the refused pairs'
    errors. Runs on a worker."""
    return _call(_slew.table_rows, file, text, pairs, out, seed, particles, iterations, deadline)


def batches(pairs: Sequence[Pair], size: int) -> List[List[Pair]]:
    return [list(pairs[i : i + size]) for i in range(0, len(pairs), size)]


def run(
    catalogue: str,
    *,
    client,
    out: str,
    pairs_file: Optional[str] = None,
    shard: Optional[str] = None,
    batch: int = 4,
    seed: int = 1,
    particles: Optional[int] = None,
    iterations: Optional[int] = None,
    deadline: Optional[float] = None,
    quiet: bool = False,
) -> int:
    """Plans the table of ``catalogue`` on the Dask ``client`` into ``out``; returns the number
    of rows written by this run."""
    from distributed import as_completed

    if batch < 1:
        raise ValueError("batch: expected at least 1 pair per task")
    with open(catalogue) as f:
        text = f.read()
    todo = _call(_slew.table_pairs, catalogue, text, pairs_file, shard)
    done, whole = _call(_slew.table_done, catalogue, text, out)
    done = set(map(tuple, done))
    left = [p for p in todo if tuple(p) not in done]
    with open(out, "a+b") as f:
        f.truncate(whole)
        if whole == 0:
            f.write(_slew.table_header(out).encode())
    if not quiet:
        print(
            f"{catalogue}: {len(todo)} pairs in this run, {len(todo) - len(left)} already in {out}, "
            f"{len(left)} to plan",
            file=sys.stderr,
        )
    work = batches(left, batch)
    futures = [
        client.submit(plan_batch, catalogue, text, b, out, seed, particles, iterations, deadline, pure=False)
        for b in work
    ]
    index = {f.key: i for i, f in enumerate(futures)}
    finished = {}
    next_to_write, written, clock = 0, 0, time.monotonic()
    with open(out, "ab") as f:
        for future in as_completed(futures):
            lines, errors = future.result()
            for e in errors:
                print(e, file=sys.stderr)
            finished[index[future.key]] = lines
            while next_to_write in finished:
                f.write("".join(finished.pop(next_to_write)).encode())
                f.flush()
                written += len(work[next_to_write])
                next_to_write += 1
            if not quiet and written:
                rate = written / (time.monotonic() - clock)
                eta = (len(left) - written) / rate if rate > 0 else float("inf")
                print(f"\r{written}/{len(left)} slews, {rate:.2f} slews/s, {eta:.0f} s left", end="", file=sys.stderr)
    if not quiet:
        print(file=sys.stderr)
    return written


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m slew.table", description=__doc__.split("\n\n")[0])
    p.add_argument("catalogue")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--scheduler", help="a Dask scheduler's address, tcp://HOST:PORT")
    where.add_argument("--local", type=int, metavar="WORKERS", help="start a LocalCluster of this many workers")
    p.add_argument("--out", required=True, help="the table: .jsonl or .json for JSON lines, else CSV")
    p.add_argument("--pairs", help="plan only these pairs: FROM,TO lines")
    p.add_argument("--shard", help="I/N: a deterministic 1/N of the pairs")
    p.add_argument("--batch", type=int, default=4, help="pairs per task (default 4)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--particles", type=int)
    p.add_argument("--iterations", type=int)
    p.add_argument("--deadline", type=float, help="seconds per slew")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    from distributed import Client, LocalCluster

    from . import SlewError

    cluster = LocalCluster(n_workers=a.local, threads_per_worker=1, dashboard_address=None) if a.local else None
    try:
        with Client(cluster if cluster else a.scheduler) as client:
            run(
                a.catalogue,
                client=client,
                out=a.out,
                pairs_file=a.pairs,
                shard=a.shard,
                batch=a.batch,
                seed=a.seed,
                particles=a.particles,
                iterations=a.iterations,
                deadline=a.deadline,
                quiet=a.quiet,
            )
    except SlewError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    finally:
        if cluster:
            cluster.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
