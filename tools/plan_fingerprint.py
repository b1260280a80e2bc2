#!/usr/bin/env python3
"""Fingerprints of the plans and guesses under an output folder, recorded or compared.

A restructuring that claims "the same plans, bit for bit" proves it here: every guess.json,
plan.json, plan_f.json and plan_g.json below DIR contributes its final time, status,
switch times, segment durations and executed torque parameters.

    plan_fingerprint.py record DIR OUT.json     write the fingerprints of DIR
    plan_fingerprint.py compare DIR BASE.json   exit 1 unless DIR matches BASE

Numbers match when |a - b| <= 1e-12 * max(1, |a|): the plans are computed by the same
deterministic arithmetic, so anything above rounding of the printed value is a change.

Bit-for-bit holds on one kind of processor: the C library picks its sin, cos and exp by the
processor's features, and their last bits can differ. The record names the processor it was
made on; on another one the comparison is looser and says so: status, feasibility, stage and
mesh exactly, tf, switch times and segment durations to 1e-6, iteration counts and the
executed plan's parameters not at all.
"""
import json, math, os, sys

TOLERANCE = 1e-12
PLAN_FILES = ("guess.json", "plan.json", "plan_f.json", "plan_g.json")


LOOSE = 1e-6
LOOSE_SKIP = ("iterations", "executed")


def machine():
    """The processor model and the features the C library's maths dispatches on."""
    model, flags = "unknown", set()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name") and model == "unknown":
                model = line.split(":", 1)[1].strip()
            if line.startswith("flags") and not flags:
                flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return f"{model} [{' '.join(f for f in ('avx2', 'fma', 'avx512f') if f in flags)}]"


def fingerprint(doc):
    keys = ("stage", "status", "feasible", "verified", "tf", "switch_times",
            "segment_degrees", "segment_durations", "executed", "iterations")
    return {k: doc[k] for k in keys if k in doc}


def collect(root):
    out = {}
    for d, _, files in os.walk(root):
        for f in sorted(files):
            if f in PLAN_FILES:
                path = os.path.join(d, f)
                with open(path) as fh:
                    out[os.path.relpath(path, root)] = fingerprint(json.load(fh))
    return dict(sorted(out.items()))


def differences(a, b, where="", tolerance=TOLERANCE, skip=()):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in skip:
                continue
            if k not in a or k not in b:
                yield f"{where}.{k}: present on one side only"
            else:
                yield from differences(a[k], b[k], f"{where}.{k}", tolerance, skip)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            yield f"{where}: {len(a)} entries against {len(b)}"
        else:
            for i, (x, y) in enumerate(zip(a, b)):
                yield from differences(x, y, f"{where}[{i}]", tolerance, skip)
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        if not (abs(a - b) <= tolerance * max(1.0, abs(a)) or (math.isnan(a) and math.isnan(b))):
            yield f"{where}: {a!r} against {b!r}"
    elif a != b:
        yield f"{where}: {a!r} against {b!r}"


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("record", "compare"):
        sys.exit(__doc__)
    mode, root, base = sys.argv[1:]
    now = collect(root)
    if not now:
        sys.exit(f"no plan or guess files under {root}")
    if mode == "record":
        with open(base, "w") as fh:
            json.dump({"machine": machine(), "plans": now}, fh, indent=1, sort_keys=True)
            fh.write("\n")
        print(f"recorded {len(now)} files in {base} on {machine()}")
        return
    with open(base) as fh:
        recorded = json.load(fh)
    here = machine()
    if recorded.get("machine") == here:
        found = list(differences(recorded["plans"], now))
        how = "bit for bit (1e-12)"
    else:
        found = list(differences(recorded["plans"], now, tolerance=LOOSE, skip=LOOSE_SKIP))
        how = (f"recorded on {recorded.get('machine')}, run on {here}: to {LOOSE:g}, "
               "iteration counts and executed parameters not compared")
    for line in found[:50]:
        print("differs:", line)
    print(f"{len(now)} files compared with {base}, {how}: "
          f"{'the same' if not found else f'{len(found)} differences'}")
    sys.exit(1 if found else 0)


if __name__ == "__main__":
    main()
