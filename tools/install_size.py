#!/usr/bin/env python3
"""What each of urblc's dependencies adds to an install, measured in this environment.

For every requirement of urblc (``pyproject.toml``'s dependencies, or an extra with
``--extra NAME``) the size on disk of the distributions it pulls in that nothing pulled in
before it (so shared packages such as numpy count once, for the first that needs them).

Usage: python tools/install_size.py [--extra test]
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.metadata as md
import os
import re

from packaging.requirements import Requirement


def size(dist: md.Distribution) -> int:
    total = 0
    for file in dist.files or []:
        with contextlib.suppress(OSError):  # a listed file may be gone
            total += os.path.getsize(dist.locate_file(file))
    return total


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def closure(name: str, extras: set[str], seen: set[str]) -> list[md.Distribution]:
    """The distributions ``name`` (with ``extras``) needs that are not in ``seen``."""
    key = canonical(name)
    try:
        dist = md.distribution(name)
    except md.PackageNotFoundError:
        return []
    out = [] if key in seen else [dist]
    seen.add(key)
    for text in dist.requires or []:
        req = Requirement(text)
        wanted = extras or {""}  # a requirement of one of the extras asked for, or plain
        if req.marker is not None and not any(req.marker.evaluate({"extra": e}) for e in wanted):
            continue
        if canonical(req.name) not in seen:
            out += closure(req.name, set(req.extras), seen)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--extra", help="also measure this extra of urblc (e.g. test)")
    args = parser.parse_args()
    urblc = md.distribution("urblc")
    seen = {"urblc"}
    rows, total = [], 0
    for text in urblc.requires or []:
        req = Requirement(text)
        if req.marker is not None and not req.marker.evaluate({"extra": args.extra or ""}):
            continue
        dists = closure(req.name, set(req.extras), seen)
        mb = sum(size(d) for d in dists) / 1e6
        total += mb
        names = ", ".join(sorted(d.metadata["Name"] for d in dists))
        rows.append((mb, req.name, names))
    for mb, name, names in rows:
        print(f"{mb:8.1f} MB  {name:<12} {names}")
    print(f"{total:8.1f} MB  in all")


if __name__ == "__main__":
    main()
