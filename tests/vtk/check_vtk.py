#!/usr/bin/env python3
"""Reads a run folder's ParaView output with VTK itself and checks it against the
run's .npy arrays: `check_vtk.py DIR ARRAY...`, each ARRAY a name (a cell array
or a vertex slot), or a name and its part as `NAME@xedge` / `NAME@yedge` /
`NAME@vertex` (a `let` at vertices). For every time step of fields.pvd each
named array must be in one of its datasets (parts): cell arrays and vertex slots
in `fields_t<T>.vti`, whose origin is vertex (0, 0); x-edge and y-edge arrays as
point data of `fields_xedge_t<T>.vti` / `fields_yedge_t<T>.vti`, whose origin is
half a cell along x / y; vertex lets in `fields_vertex_t<T>.vti`. Cell and edge arrays equal their `<name>_t<T>.npy`
exactly, vertex arrays on their first ny x nx points. Exits non-zero with a
message on any difference."""
import sys
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

PART_STEM = {"": "fields_t", "xedge": "fields_xedge_t", "yedge": "fields_yedge_t", "vertex": "fields_vertex_t"}


def main() -> int:
    run = Path(sys.argv[1])
    wanted = [(a.split("@") + [""])[:2] for a in sys.argv[2:]]
    unknown = [f"{n}@{p}" for n, p in wanted if p not in PART_STEM]
    if not wanted or unknown:
        print(f"usage: check_vtk.py DIR NAME[@xedge|@yedge|@vertex]... (unknown: {unknown})")
        return 2
    collection = ET.parse(run / "fields.pvd").getroot()
    datasets = collection.findall("./Collection/DataSet")
    if not datasets:
        print(f"{run}/fields.pvd lists no datasets")
        return 1
    steps = defaultdict(list)
    for ds in datasets:
        steps[ds.get("timestep")].append(ds.get("file"))
    checked = 0
    spacing = None
    for t, files in steps.items():
        images = {}
        for f in files:
            reader = vtk.vtkXMLImageDataReader()
            reader.SetFileName(str(run / f))
            reader.Update()
            images[f] = reader.GetOutput()
        for name, location in wanted:
            stem = PART_STEM[location]
            file = next((f for f in files if f.startswith(stem)), None)
            if file is None:
                print(f"t = {t}: no {stem}*.vti in fields.pvd for {name}")
                return 1
            image = images[file]
            nx, ny, _ = (n - 1 for n in image.GetDimensions())
            spacing = image.GetSpacing()
            origin = image.GetOrigin()
            want_origin = {"xedge": (0.5 * spacing[0], 0.0), "yedge": (0.0, 0.5 * spacing[1])}.get(location, (0.0, 0.0))
            if not np.allclose(origin[:2], want_origin):
                print(f"{file}: origin {origin[:2]}, expected {want_origin}")
                return 1
            key = name.replace(".", "_")
            npy = run / f"{key}_t{t}.npy"
            if not npy.exists():
                print(f"{npy} missing")
                return 1
            expected = np.load(npy)
            cell = image.GetCellData().GetArray(name)
            point = image.GetPointData().GetArray(name)
            if location:
                if point is None:
                    print(f"{file}: no point array {name}")
                    return 1
                got = vtk_to_numpy(point).reshape(ny + 1, nx + 1)
            elif cell is not None:
                got = vtk_to_numpy(cell).reshape(ny, nx)
            elif point is not None:
                got = vtk_to_numpy(point).reshape(ny + 1, nx + 1)[:-1, :-1]
            else:
                print(f"{file}: no array {name}")
                return 1
            if got.shape != expected.shape or not np.array_equal(got, expected):
                diff = np.abs(got - expected).max() if got.shape == expected.shape else "shape"
                print(f"{file}: {name} differs from {npy.name} ({diff})")
                return 1
            checked += 1
        print(f"t = {t}: {', '.join(files)}: {', '.join(n for n, _ in wanted)} equal")
    print(f"{checked} arrays read back with VTK {vtk.vtkVersion.GetVTKVersion()} equal their .npy (spacing {spacing[0]} x {spacing[1]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
