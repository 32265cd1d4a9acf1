#!/usr/bin/env python3
"""Regenerates the reader fixtures of tests/mesh/io.rs (not run by the tests or CI).

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install meshio gmsh vtk
    /tmp/venv/bin/python make_fixtures.py SOURCE.vtu

SOURCE.vtu is the r = 2 unit disk written by motile with point data u = x, w = (x, y) and cell
data area (`write_vtu` in ASCII or binary); the VTK fixtures are rewrites of it. Names end in
.txt/.bin because the repository ignores *.vtu and *.msh outputs.
Versions used: meshio 5.3.5, gmsh 4.15.2, vtk 9.7.2.
"""

import os
import sys

import numpy as np


def meshio_files():
    import meshio

    # 3x2 unit quads on [0,3]x[0,2], cell 4 clockwise, two lines, an unused point (9, 9).
    pts = np.array([[i, j, 0.0] for j in range(3) for i in range(4)] + [[9.0, 9.0, 0.0]])
    quads = np.array([[j * 4 + i, j * 4 + i + 1, j * 4 + i + 5, j * 4 + i + 4]
                      for j in range(2) for i in range(3)])
    quads[4] = quads[4][[0, 3, 2, 1]]
    lines = np.array([[0, 1], [1, 2]])
    n = len(pts)
    m = meshio.Mesh(
        pts,
        [("line", lines), ("quad", quads)],
        point_data={
            "u": np.array([0.1 * k + 1.0 / 3.0 for k in range(n)]),
            "v": np.sin(np.arange(n, dtype=float)),
            "velocity": np.stack([pts[:, 0], -pts[:, 1]], axis=1),
        },
        cell_data={"id": [np.array([100.0, 101.0]), np.arange(6, dtype=float)]},
    )
    for name, kw in [("ascii", dict(binary=False)),
                     ("binary", dict(binary=True, compression=None)),
                     ("zlib", dict(binary=True, compression="zlib"))]:
        meshio.write(f"meshio_{name}.vtu.txt", m, file_format="vtu", **kw)


def gmsh_files():
    import gmsh

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("disk")
    gmsh.model.occ.addDisk(0, 0, 0, 1, 1)
    gmsh.model.occ.synchronize()
    gmsh.model.addPhysicalGroup(2, [1], name="cell")
    gmsh.model.addPhysicalGroup(1, [1], name="membrane")
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.5)
    gmsh.option.setNumber("Mesh.RecombineAll", 1)
    gmsh.option.setNumber("Mesh.Algorithm", 8)
    gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 2)
    gmsh.model.mesh.generate(2)
    for version, name in [(4.1, "gmsh_disk_41.msh.txt"), (2.2, "gmsh_disk_22.msh.txt")]:
        gmsh.option.setNumber("Mesh.MshFileVersion", version)
        gmsh.write("fixture.msh")
        os.replace("fixture.msh", name)
    gmsh.model.add("rect")
    gmsh.model.occ.addRectangle(0, 0, 0, 2, 1)
    gmsh.model.occ.synchronize()
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.model.mesh.setTransfiniteSurface(1)
    gmsh.model.mesh.generate(2)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.SaveParametric", 1)
    gmsh.write("fixture.msh")
    os.replace("fixture.msh", "gmsh_rect_parametric_41.msh.txt")
    gmsh.finalize()


def vtk_files(source):
    import vtk

    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(source)
    reader.Update()
    grid = reader.GetOutput()

    def write(name, mode, encode=None, compress=True, header64=False):
        w = vtk.vtkXMLUnstructuredGridWriter()
        w.SetFileName(name)
        w.SetInputData(grid)
        getattr(w, f"SetDataModeTo{mode}")()
        if encode is not None:
            w.SetEncodeAppendedData(encode)
        if compress:
            w.SetCompressorTypeToZLib()
        else:
            w.SetCompressorTypeToNone()
        if header64:
            w.SetHeaderTypeToUInt64()
        else:
            w.SetHeaderTypeToUInt32()
        assert w.Write() == 1

    write("vtk_appended_raw_zlib.vtu.bin", "Appended", encode=0, compress=True)
    write("vtk_appended_base64.vtu.txt", "Appended", encode=1, compress=False, header64=True)
    write("vtk_binary_zlib.vtu.txt", "Binary", compress=True, header64=True)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    meshio_files()
    gmsh_files()
    vtk_files(sys.argv[1])
