"""The 3D picture of the cantilever: deformed ANCF beams over the deformed solid mesh.

The ANCF surface comes from the ``surface`` sweep of the cantilever study:
its scene (``studies/scenes/cantilever_surface.toml``) samples the
displacement along eight lines X = 0..L at the corners and layer interfaces
of the cross-section.  Within a layer the ANCF position is linear in y and z,
so the ring of eight lines spans the deformed surface exactly up to the
sampling along X (two points per element).  The solid is the VTK file of
the deformed mesh that the study's q2-q1 [24, 2, 2] NH run writes
(``output.vtk``, geometry already moved by u).

Rendered with pyvista off screen (``pyvista.OFF_SCREEN``; a warning about
a missing DISPLAY is harmless).  Without the VTK file or the ANCF cases the
picture is skipped, and the report says so by not listing it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scene.provenance import REPOSITORY

VTK = REPOSITORY / "results" / "cantilever" / "vtk" / "cantilever.reference.pvd"
SHOWN = {"sri-3": ("tab:blue", "ANCF sri, NoL 3"), "full-1": ("tab:red", "ANCF full, NoL 1")}


def ancf_surface(case) -> np.ndarray:
    """Deformed positions, shape (points along X, ring + 1, 3): the ring closed on itself."""
    lines = case.value("lines")
    names = sorted((n for n in lines if n.startswith("edge")), key=lambda n: int(n[4:]))
    rings = []
    for name in names + names[:1]:
        spec = next(line for line in case.scene["lines"] if line["name"] == name)
        start, end = np.asarray(spec["start"]), np.asarray(spec["end"])
        s = np.asarray(lines[name]["s"]) / np.linalg.norm(end - start)
        rings.append(start + s[:, None] * (end - start) + np.asarray(lines[name]["values"]))
    return np.stack(rings, axis=1)


def cantilever_picture(results, path: Path, vtk: Path = VTK, source: str = "") -> list[Path]:
    """Render ``path`` (PNG, with ``source`` in its text metadata like every figure of the
    studies); returns ``[path]``, or ``[]`` if an ingredient is missing."""
    cases = {m: results.one("surface", model=m) for m in SHOWN} if "surface" in results.sweeps else {}
    cases = {m: c for m, c in cases.items() if c is not None}
    if not cases or not Path(vtk).exists():
        return []
    import pyvista as pv   # noqa: PLC0415 (only the cantilever report needs it)
    pv.OFF_SCREEN = True
    solid = pv.read(str(vtk))
    solid = solid[0] if isinstance(solid, pv.MultiBlock) else solid
    plotter = pv.Plotter(off_screen=True, window_size=(1400, 1000))
    plotter.set_background("white")
    plotter.add_mesh(solid, color="lightgray", opacity=0.35)
    plotter.add_mesh(solid.extract_all_edges(), color="black", line_width=1)
    legend = [("solid q2-q1 24x2x2", "black")]
    for model, case in cases.items():
        points = ancf_surface(case)
        grid = pv.StructuredGrid(points[..., 0], points[..., 1], points[..., 2])
        colour, text = SHOWN[model]
        plotter.add_mesh(grid, color=colour, opacity=0.55)
        legend.append((text, colour))
    beam = case.scene["beam"]
    box = pv.Box((0.0, beam["length"], -beam["height"] / 2, beam["height"] / 2,
                  -beam["width"] / 2, beam["width"] / 2))
    plotter.add_mesh(box, style="wireframe", color="gray", line_width=1)
    legend.append(("undeformed", "gray"))
    box_actor = plotter.add_legend(legend, bcolor="white", face="rectangle", size=(0.3, 0.14))
    box_actor.SetPosition(0.42, 0.25)        # the empty lower middle of the frame, clear of the axes
    plotter.show_bounds(xtitle="X (m)", ytitle="Y (m)", ztitle=" ", show_zaxis=False, show_zlabels=False,
                        fmt="%.2f", color="black", font_size=12)   # an empty title makes VTK log errors
    plotter.add_text("Cantilever under self-weight, NH: ANCF surfaces over the deformed solid",
                     font_size=12, color="black")
    # Parallel projection, seen from +Z turned by 30 degrees about the vertical:
    # the screen height stays Y, so the Y ticks hold for every part of the picture.
    plotter.enable_parallel_projection()
    focus = (0.5 * beam["length"], -0.53 * beam["length"], 0.0)
    turn = np.radians(30.0)
    plotter.camera_position = [(focus[0] + 5 * np.sin(turn), focus[1], 5 * np.cos(turn)), focus, (0, 1, 0)]
    plotter.camera.parallel_scale = 0.67 * beam["length"]
    plotter.reset_camera_clipping_range()
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return [save_png(image, Path(path), source)]


def save_png(image: np.ndarray, path: Path, source: str) -> Path:
    """Write an RGB(A) array as PNG atomically, with ``source`` as its ``Source`` text chunk."""
    from PIL import Image, PngImagePlugin   # noqa: PLC0415 (pyvista's dependency)
    info = PngImagePlugin.PngInfo()
    info.add_text("Source", source)
    info.add_text("Software", "pyvista")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    Image.fromarray(image).save(tmp, pnginfo=info)
    tmp.replace(path)
    return path
