#!/usr/bin/env python3
"""Worst-case stack of a call chain from GCC's -fcallgraph-info=su files.

  stack-chain.py [--max BYTES] ROOT[,ROOT...] file.ci...

For each root prints the deepest chain (sum of the static frame sizes of
-fstack-usage along the call graph; the core has no recursion, so the graph
is a DAG) and its total; with --max, fails (exit 1) when a root's chain is
larger. A call to a function without a frame size (newlib's
sin, memcpy, ...) counts 0 and is listed; an indirect call is listed too (its
targets are not known statically). A static function is resolved in its own
file first, then among the externally visible ones.
"""
import re
import sys

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
SIZE = re.compile(r'\\n(\d+) bytes \((static|dynamic|dynamic,bounded)\)')


def load(files):
    frames = {}      # (file, name) -> (bytes, kind)
    edges = {}       # (file, name) -> [callee names]
    for path in files:
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        for m in NODE.finditer(text):
            s = SIZE.search(m.group(2))
            if s:
                frames[(path, m.group(1))] = (int(s.group(1)), s.group(2))
        for m in EDGE.finditer(text):
            edges.setdefault((path, m.group(1)), []).append(m.group(2))
    by_name = {}
    for (path, name) in frames:
        by_name.setdefault(name, []).append(path)
    return frames, edges, by_name


def resolve(frames, by_name, path, name):
    if (path, name) in frames:
        return (path, name)
    paths = by_name.get(name, [])
    return (paths[0], name) if paths else None


def worst(frames, edges, by_name, key, memo, externals):
    if key in memo:
        return memo[key]
    memo[key] = (0, [])  # guard: a cycle would count once (none expected)
    best = (0, [])
    for callee in edges.get(key, []):
        k = resolve(frames, by_name, key[0], callee)
        if k is None:
            externals.add(callee)
            continue
        sub = worst(frames, edges, by_name, k, memo, externals)
        if sub[0] > best[0]:
            best = sub
    size = frames[key][0]
    memo[key] = (size + best[0], [(key[1], size, frames[key][1])] + best[1])
    return memo[key]


def main():
    args = sys.argv[1:]
    limit = None
    if len(args) >= 2 and args[0] == "--max":
        limit = int(args[1])
        args = args[2:]
    if len(args) < 2:
        print(__doc__)
        return 2
    roots = args[0].split(",")
    frames, edges, by_name = load(args[1:])
    status = 0
    for root in roots:
        key = resolve(frames, by_name, "", root)
        if key is None:
            print(f"stack-chain: {root}: not found")
            status = 1
            continue
        externals = set()
        total, chain = worst(frames, edges, by_name, key, {}, externals)
        print(f"stack-chain: {root}: worst case {total} B static")
        for name, size, kind in chain:
            short = name.rsplit(":", 1)[-1]   # static functions: "file:name"
            print(f"    {size:6d} B  {short}{'' if kind == 'static' else '  (' + kind + ')'}")
        ext = sorted(e for e in externals if e != "__indirect_call")
        if ext:
            print("    not counted (no frame size: libm/libc): " + " ".join(ext))
        if "__indirect_call" in externals:
            print("    has indirect calls (targets not known statically)")
        if limit is not None and total > limit:
            print(f"stack-chain: {root}: {total} B is above the limit of {limit} B")
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
