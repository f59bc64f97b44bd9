"""Open a bedload run in ParaView's default XDMF reader and render its last snapshot.

    xvfb-run -a pvpython docs/paraview/render.py RUN.h5 OUT.png

Opens RUN.xmf (bed and grains) and, when present, RUN_flow.xmf or, for a flow-only run,
RUN.xmf (the velocity field), exactly as double-clicking them in ParaView does; prints what
the reader built (points, cells, arrays per block), so that a script can check it; and draws
the bed and the grains as spheres of their radius over a slice of the streamwise velocity
at mid-width. Exits 1 if the reader builds an empty block or drops an array.
"""
import os
import sys

from paraview import servermanager
from paraview.simple import (ColorBy, GetActiveViewOrCreate, GetAnimationScene, GetColorTransferFunction,
                             OpenDataFile, ResetCamera, SaveScreenshot, Show, Slice, UpdatePipeline)


def blocks(source):
    """(name, points, cells, point arrays) of every leaf block the reader built."""
    data = servermanager.Fetch(source)
    found = []

    def visit(d, name):
        if d.IsA("vtkMultiBlockDataSet"):
            for k in range(d.GetNumberOfBlocks()):
                meta = d.GetMetaData(k) if d.HasMetaData(k) else None
                child = meta.Get(d.NAME()) if meta is not None and meta.Has(d.NAME()) else f"{name}/{k}"
                visit(d.GetBlock(k), child)
        elif d.IsA("vtkMultiPieceDataSet"):
            for k in range(d.GetNumberOfPieces()):
                visit(d.GetPiece(k), name)
        elif d is not None:
            arrays = [d.GetPointData().GetArrayName(i) for i in range(d.GetPointData().GetNumberOfArrays())]
            comps = {a: d.GetPointData().GetArray(a).GetNumberOfComponents() for a in arrays}
            found.append((name, d.GetNumberOfPoints(), d.GetNumberOfCells(), comps))

    visit(data, "")
    return found


def main(run, png):
    # Absolute: the reader resolves the HDF5 name against the folder of the path it was given,
    # and a bare file name has none.
    stem = os.path.splitext(os.path.abspath(run))[0]
    points_file, flow_file = stem + ".xmf", stem + "_flow.xmf"
    view = GetActiveViewOrCreate("RenderView")
    view.ViewSize = [1400, 700]
    view.OrientationAxesVisibility = 1
    failed = False
    sources = []
    for path in (points_file, flow_file):
        if not os.path.exists(path):
            continue
        reader = OpenDataFile(path)
        print(f"{os.path.basename(path)}: reader {reader.GetXMLName()}, times {len(reader.TimestepValues or [])}")
        sources.append(reader)
    scene = GetAnimationScene()
    scene.UpdateAnimationUsingDataTimeSteps()
    scene.AnimationTime = scene.EndTime
    for reader in sources:
        UpdatePipeline(scene.EndTime, reader)
        for name, points, cells, arrays in blocks(reader):
            kind = "grains" if "angular_velocity" in arrays else "bed" if "radius" in arrays else "flow"
            print(f"  {kind} block {name}: {points} points, {cells} cells, arrays {arrays}")
            if points == 0 or cells == 0 or ("velocity" not in arrays and "radius" not in arrays):
                failed = True
        arrays = {a for b in blocks(reader) for a in b[3]}
        if "radius" in arrays:
            shown = Show(reader, view)
            shown.SetRepresentationType("Point Gaussian")
            shown.ScaleByArray = 1
            shown.SetScaleArray = ["POINTS", "radius"]
            shown.ScaleTransferFunction.Points = [0.0, 0.0, 0.5, 0.0, 1.0, 1.0, 0.5, 0.0]
            shown.GaussianRadius = 1.0
            shown.ShaderPreset = "Sphere"
            ColorBy(shown, ("POINTS", "velocity", "X"))
        elif "velocity" in arrays:
            cut = Slice(Input=reader)
            cut.SliceType.Normal = [0.0, 1.0, 0.0]
            shown = Show(cut, view)
            ColorBy(shown, ("POINTS", "velocity", "X"))
            GetColorTransferFunction("velocity").ApplyPreset("Blue Orange (divergent)", True)
            shown.SetScalarBarVisibility(view, True)
    view.CameraPosition = [0.5, -3.0, 0.6]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    ResetCamera(view)
    SaveScreenshot(png, view, ImageResolution=[1400, 700])
    print(f"wrote {png}")
    return 1 if failed else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    code = main(sys.argv[1], sys.argv[2])
    sys.stdout.flush()
    # pvpython 5.11 under Xvfb can crash while tearing down the render window; the work is
    # done and flushed by now, so leave without the teardown.
    os._exit(code)
