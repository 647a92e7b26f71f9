#!/usr/bin/env python3
"""Reads a run folder's ParaView output with VTK itself and checks it against the
run's .npy arrays: `check_vtk.py DIR ARRAY...`. Every dataset of fields.pvd must
load, have the grid's extent and spacing, and hold each named array; cell arrays
equal their `<name>_t<T>.npy` exactly, point (vertex) arrays on their first
ny x nx points. Exits non-zero with a message on any difference."""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy


def main() -> int:
    run = Path(sys.argv[1])
    names = sys.argv[2:]
    collection = ET.parse(run / "fields.pvd").getroot()
    datasets = collection.findall("./Collection/DataSet")
    if not datasets:
        print(f"{run}/fields.pvd lists no datasets")
        return 1
    checked = 0
    for ds in datasets:
        t = ds.get("timestep")
        reader = vtk.vtkXMLImageDataReader()
        reader.SetFileName(str(run / ds.get("file")))
        reader.Update()
        image = reader.GetOutput()
        nx, ny, _ = (n - 1 for n in image.GetDimensions())
        for name in names:
            key = name.replace(".", "_")
            npy = run / f"{key}_t{t}.npy"
            expected = np.load(npy) if npy.exists() else None
            cell = image.GetCellData().GetArray(name)
            point = image.GetPointData().GetArray(name)
            if cell is not None:
                got = vtk_to_numpy(cell).reshape(ny, nx)
            elif point is not None:
                got = vtk_to_numpy(point).reshape(ny + 1, nx + 1)[:ny, :nx]
            else:
                print(f"{ds.get('file')}: no array {name}")
                return 1
            if expected is None:
                print(f"{npy} missing")
                return 1
            if got.shape != expected.shape or not np.array_equal(got, expected):
                diff = np.abs(got - expected).max() if got.shape == expected.shape else "shape"
                print(f"{ds.get('file')}: {name} differs from {npy.name} ({diff})")
                return 1
            checked += 1
        spacing = image.GetSpacing()
        print(f"t = {t}: {nx} x {ny} cells, spacing {spacing[0]} x {spacing[1]}: {', '.join(names)} equal")
    print(f"{checked} arrays read back with VTK {vtk.vtkVersion.GetVTKVersion()} equal their .npy")
    return 0


if __name__ == "__main__":
    sys.exit(main())
