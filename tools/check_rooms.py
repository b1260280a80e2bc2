#!/usr/bin/env python3
"""The rule of the house, checked: which room of src/ may use which, and no import circles.

Rooms, lowest first: domain, stage_one and stage_two (the library; the two stages side by
side, neither using the other), report, commands (the binary). A module may use its own room
and the rooms the table below allows; unit tests (`#[cfg(test)] mod tests`) may look anywhere.
Modules are files; a circle is a strongly connected set of more than one file.

    python3 tools/check_rooms.py [SRC]      exit 1 on a forbidden arrow or a circle
"""
import os, re, sys

ALLOWED = {
    "domain": {"domain"},
    "stage_one": {"domain", "stage_one"},
    "stage_two": {"domain", "stage_two"},
    "pipeline": {"domain", "stage_one", "stage_two", "pipeline"},
    "report": {"domain", "stage_one", "stage_two", "pipeline", "report"},
    "commands": {"domain", "stage_one", "stage_two", "pipeline", "report", "commands"},
}
LIBRARY = {"domain", "stage_one", "stage_two", "pipeline"}


def modules(src):
    out = {}
    for d, _, files in os.walk(src):
        for f in files:
            if f.endswith(".rs"):
                path = os.path.join(d, f)
                parts = os.path.relpath(path, src)[:-3].split(os.sep)
                if parts[-1] in ("mod", "lib", "main"):
                    parts = parts[:-1]
                out[tuple(parts)] = path
    return out


def uses(text, module, is_library, mods):
    """The modules that `text` (of `module`) names by path."""
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"#\[cfg\(test\)\]\s*mod\s+tests\s*\{.*", "", text, flags=re.S)
    found = set()
    for m in re.finditer(r"\b(crate|slew|super)((?:::\w+)+)(::\{[^}]*\})?", text):
        head, rest = m.group(1), m.group(2).split("::")[1:]
        if head == "slew" or (head == "crate" and is_library):
            base = rest
        elif head == "crate":
            base = rest
        else:
            base = list(module[:-1]) + rest
        paths = [base]
        if m.group(3):
            inner = m.group(3)[3:-1]
            paths = [base + [p.strip().split("::")[0]] for p in inner.split(",") if p.strip()]
        for p in paths:
            for n in range(len(p), 0, -1):
                if tuple(p[:n]) in mods:
                    if tuple(p[:n]) != module:
                        found.add(tuple(p[:n]))
                    break
    return found


def circles(edges):
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(group)

    sys.setrecursionlimit(10000)
    for v in edges:
        if v not in index:
            visit(v)
    return out


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else "src"
    mods = modules(src)
    edges, problems = {}, []
    for m, path in mods.items():
        room = m[0] if m else ""
        text = open(path).read()
        edges[m] = uses(text, m, room in LIBRARY or m == (), mods)
        if room not in ALLOWED:
            continue
        for target in edges[m]:
            if target and target[0] not in ALLOWED[room]:
                problems.append(f"{path}: {room} may not use {'::'.join(target)}")
    for group in circles(edges):
        problems.append("circle: " + ", ".join(sorted("/".join(g) or "root" for g in group)))
    for p in problems:
        print(p)
    print(f"{len(mods)} modules in {len(ALLOWED)} rooms: "
          f"{'the rule holds' if not problems else f'{len(problems)} problems'}")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
