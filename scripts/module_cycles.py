#!/usr/bin/env python3
"""Prints the module cycles of Rust source trees and exits 1 if there is one.

Usage: module_cycles.py SRC_DIR [SRC_DIR ...]

Module A depends on module B when code under A names B by a path
(`crate::b::...`, `super::b`, `use crate::{b, ...}`). Dependencies are
counted between siblings, at every level of the tree: `gpu::resample` naming
`gpu::image_pass::job` is the edge resample -> image_pass. Comments (doc
links included) are not code and are ignored. A name reached through a
parent's re-export counts as the parent, so this sees the cycles that paths
show, which are the ones a reader follows.
"""

import collections
import os
import re
import sys

PATH = re.compile(r"\b((?:crate|super|self)(?:::\w+)+)")
GROUP = re.compile(r"\b((?:crate|super|self)(?:::\w+)*)::\{([^}]*)\}", re.S)


def modules(root):
    """{module path (tuple): source without comments} for one crate."""
    files = {}
    for dirpath, _, names in os.walk(root):
        for name in names:
            if not name.endswith(".rs"):
                continue
            path = os.path.join(dirpath, name)
            parts = os.path.relpath(path, root)[:-3].split(os.sep)
            if parts[-1] == "mod":
                parts = parts[:-1]
            if parts in (["lib"], ["main"]):
                parts = []
            with open(path, encoding="utf-8") as f:
                files[tuple(parts)] = re.sub(r"//.*", "", f.read())
    return files


def resolve(mods, cur, path):
    """The deepest module a path names, or None for an outside crate."""
    parts = path.split("::")
    if parts[0] == "crate":
        base, parts = [], parts[1:]
    else:
        base = list(cur)
        while parts and parts[0] in ("super", "self"):
            if parts[0] == "super":
                base = base[:-1]
            parts = parts[1:]
    best = tuple(base) if tuple(base) in mods else None
    for p in parts:
        base = base + [p]
        if tuple(base) not in mods:
            break
        best = tuple(base)
    return best


def sibling_edges(files):
    """{(a, b): example} for siblings a != b where code under a names b."""
    mods = set(files)
    edges = {}
    for cur, src in files.items():
        refs = [m.group(1) for m in PATH.finditer(src)]
        for m in GROUP.finditer(src):
            refs += [m.group(1) + "::" + t for t in re.findall(r"\w+(?:::\w+)*", m.group(2))]
        for ref in refs:
            target = resolve(mods, cur, ref)
            if target is None or target == cur:
                continue
            i = 0
            while i < min(len(cur), len(target)) and cur[i] == target[i]:
                i += 1
            if i < len(cur) and i < len(target):
                edges.setdefault((cur[: i + 1], target[: i + 1]), ("::".join(cur), ref))
    return edges


def strongly_connected(edges):
    """Tarjan's components of more than one module."""
    graph = collections.defaultdict(set)
    for a, b in edges:
        graph[a].add(b)
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(comp)

    for v in sorted(set(graph) | {b for _, b in edges}):
        if v not in index:
            visit(v)
    return found


def main(roots):
    total = 0
    for root in roots:
        edges = sibling_edges(modules(root))
        comps = strongly_connected(edges)
        total += len(comps)
        for comp in comps:
            print(f"{root}: cycle {' '.join('::'.join(m) for m in comp)}")
            for a in comp:
                for b in comp:
                    if (a, b) in edges:
                        where, ref = edges[(a, b)]
                        print(f"    {'::'.join(a)} -> {'::'.join(b)} ({where} names {ref})")
        print(f"{root}: {len(edges)} dependencies between sibling modules, {len(comps)} cycles")
    return 1 if total else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["src"]))
