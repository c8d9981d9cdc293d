"""Renders the crack surface of an FCC run (vtk/cracks_STEP.vtu: a square normal to each
broken bond at its midpoint) with VTK, ParaView's engine (offscreen, no display needed),
coloured by the time each bond broke, inside the block's outline, impact face on top:

    brittle run --config examples/fcc_impact.json --out fcc --export vtk --frames 2500
    python examples/vtk_render_crack_surface.py fcc/vtk/cracks_002500.vtu fcc/crack_surface.png

(the README's assets/fcc-crack-surface.png). In ParaView: open vtk/cracks.pvd, colour by
break_time_ns; open vtk/run.pvd beside it for the particles and bonds."""
import sys

import vtk

reader = vtk.vtkXMLUnstructuredGridReader()
reader.SetFileName(sys.argv[1])
reader.Update()
surface = reader.GetOutput()
cells = surface.GetCellData()
times = cells.GetArray("break_time_ns")
print("squares (broken bonds):", surface.GetNumberOfCells())
cells.SetActiveScalars("break_time_ns")
lo, hi = times.GetRange()
lo = max(lo, 0.0)  # pre-broken bonds are -1

lut = vtk.vtkLookupTable()
lut.SetHueRange(0.667, 0.0)  # blue (early) to red (late)
lut.SetTableRange(lo, hi)
lut.SetBelowRangeColor(0.6, 0.6, 0.6, 1.0)  # pre-broken: grey
lut.UseBelowRangeColorOn()
lut.Build()
mapper = vtk.vtkDataSetMapper()
mapper.SetInputData(surface)
mapper.SetScalarModeToUseCellData()
mapper.SetLookupTable(lut)
mapper.SetScalarRange(lo, hi)
actor = vtk.vtkActor()
actor.SetMapper(mapper)

# The block's outline: the bounding box of the frame's particles (the .vtu beside it).
frame = vtk.vtkXMLUnstructuredGridReader()
frame.SetFileName(sys.argv[1].replace("cracks_", "frame_"))
frame.Update()
outline = vtk.vtkOutlineFilter()
outline.SetInputData(frame.GetOutput())
outline_mapper = vtk.vtkPolyDataMapper()
outline_mapper.SetInputConnection(outline.GetOutputPort())
box = vtk.vtkActor()
box.SetMapper(outline_mapper)
box.GetProperty().SetColor(0.2, 0.2, 0.2)

bar = vtk.vtkScalarBarActor()
bar.SetLookupTable(lut)
bar.SetTitle("broke at (ns)")
bar.SetNumberOfLabels(5)
bar.SetLabelFormat("%.0f")
bar.SetMaximumWidthInPixels(90)
bar.UnconstrainedFontSizeOn()
for t in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
    t.SetColor(0.1, 0.1, 0.1)
    t.ItalicOff()
    t.ShadowOff()
    t.SetFontSize(16)

renderer = vtk.vtkRenderer()
renderer.SetBackground(1.0, 1.0, 1.0)
for a in (actor, box):
    renderer.AddActor(a)
renderer.AddViewProp(bar)
camera = renderer.GetActiveCamera()
b = frame.GetOutput().GetBounds()
centre = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
camera.SetFocalPoint(*centre)
# From below the block's side, looking up at the cone under the impact face (z grows
# into the block: the impact face, z = 0, is at the top of the picture).
camera.SetPosition(centre[0] + 0.9 * (b[1] - b[0]), centre[1] - 1.6 * (b[3] - b[2]), centre[2] + 0.9 * (b[5] - b[4]))
camera.SetViewUp(0, 0, -1)
renderer.ResetCamera()
camera.Zoom(1.3)
window = vtk.vtkRenderWindow()
window.SetOffScreenRendering(1)
window.AddRenderer(renderer)
window.SetSize(900, 700)
window.Render()
image = vtk.vtkWindowToImageFilter()
image.SetInput(window)
image.Update()
writer = vtk.vtkPNGWriter()
writer.SetFileName(sys.argv[2])
writer.SetInputConnection(image.GetOutputPort())
writer.Write()
