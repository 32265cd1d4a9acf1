#!/usr/bin/env python3
"""Check that files written by motile open in meshio (the ParaView ecosystem's Python reader).

Usage: check_meshio.py FILE.vtu FILE.pvd [--point-data NAME ...]

- FILE.vtu: opened with meshio; it must hold only quad cells (at least one), finite points in the
  plane z = 0, point data whose arrays have one entry per point (and, with --point-data, the
  named arrays), and cell data with one entry per cell.
- FILE.pvd: parsed as a VTK Collection; it must list at least one DataSet, with finite,
  non-decreasing timesteps, and every referenced file (relative to the .pvd's directory) must
  open in meshio with the same checks.

Exits 0 when everything passes, 1 on the first failure (with a message on stderr), 2 on bad usage.
"""

import argparse
import math
import os
import sys
import xml.etree.ElementTree as ET


def fail(message):
    print(f"check_meshio: FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def check_vtu(path, required_point_data=()):
    import meshio
    import numpy as np

    try:
        mesh = meshio.read(path)
    except Exception as e:  # meshio raises many kinds
        fail(f"{path}: meshio cannot read it: {type(e).__name__}: {e}")
    types = [block.type for block in mesh.cells]
    if not types or any(t != "quad" for t in types):
        fail(f"{path}: expected only quad cells, found {types}")
    num_cells = sum(len(block.data) for block in mesh.cells)
    if num_cells == 0:
        fail(f"{path}: no cells")
    num_points = len(mesh.points)
    if not np.all(np.isfinite(mesh.points)):
        fail(f"{path}: non-finite point coordinates")
    if mesh.points.shape[1] == 3 and np.any(mesh.points[:, 2] != 0.0):
        fail(f"{path}: points off the plane z = 0")
    for block in mesh.cells:
        if block.data.min() < 0 or block.data.max() >= num_points:
            fail(f"{path}: cell connectivity out of range")
    for name in required_point_data:
        if name not in mesh.point_data:
            fail(f"{path}: no point data {name!r} (has {sorted(mesh.point_data)})")
    for name, values in mesh.point_data.items():
        if len(values) != num_points:
            fail(f"{path}: point data {name!r} has {len(values)} entries for {num_points} points")
    for name, blocks in mesh.cell_data.items():
        if sum(len(b) for b in blocks) != num_cells:
            fail(f"{path}: cell data {name!r} does not have one entry per cell")
    print(
        f"check_meshio: ok {path}: {num_cells} quads, {num_points} points, "
        f"point data {sorted(mesh.point_data)}, cell data {sorted(mesh.cell_data)}"
    )
    return mesh


def check_pvd(path, required_point_data=()):
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        fail(f"{path}: not a well-formed XML file: {e}")
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        fail(f"{path}: not a VTKFile of type Collection")
    collection = root.find("Collection")
    if collection is None:
        fail(f"{path}: no <Collection>")
    datasets = collection.findall("DataSet")
    if not datasets:
        fail(f"{path}: the collection lists no DataSet")
    base = os.path.dirname(os.path.abspath(path))
    previous = -math.inf
    for ds in datasets:
        try:
            t = float(ds.get("timestep"))
        except (TypeError, ValueError):
            fail(f"{path}: DataSet without a numeric timestep: {ds.attrib}")
        if not math.isfinite(t) or t < previous:
            fail(f"{path}: timesteps must be finite and non-decreasing ({previous} then {t})")
        previous = t
        file = ds.get("file")
        if not file:
            fail(f"{path}: DataSet without a file")
        target = file if os.path.isabs(file) else os.path.join(base, file)
        if not os.path.isfile(target):
            fail(f"{path}: DataSet file {file!r} does not exist")
        check_vtu(target, required_point_data)
    print(f"check_meshio: ok {path}: {len(datasets)} data sets, t = {datasets[0].get('timestep')} .. {previous}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("vtu", help="a .vtu file written by motile")
    parser.add_argument("pvd", help="a .pvd collection written by motile")
    parser.add_argument(
        "--point-data", action="append", default=[], metavar="NAME",
        help="a point-data array the .vtu must contain (repeatable)",
    )
    args = parser.parse_args()
    try:
        import meshio  # noqa: F401
    except ImportError:
        fail("meshio is not installed in this Python")
    check_vtu(args.vtu, args.point_data)
    check_pvd(args.pvd)
    print("check_meshio: all files open in meshio")


if __name__ == "__main__":
    main()
