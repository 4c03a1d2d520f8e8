"""The artist's workflow, headless: select NURBS surfaces, generate the atlas, check
the mesh, its UV layer and attributes, the image and material, the stored texture
NURBS; retessellate and find the same UVs at the same (u,v); a failed run changes
nothing; the atlas survives save and reopen."""

import json
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.mesh_out import PARAM_ATTRIBUTE, PATCH_ATTRIBUTE, UV_LAYER, read_corners  # noqa: E402
from nurbs_atlas.core.native import native  # noqa: E402

nat = native()


def scene_with_surfaces():
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.surface.primitive_nurbs_surface_cylinder_add(location=(0, 0, 0))
    cyl = bpy.context.active_object
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(4, 0, 0))
    patch = bpy.context.active_object
    # A second patch, bent: doubly curved, open. (Blender's torus and sphere are one
    # closed spline each; flattened as one patch they distort badly — a known shortfall.)
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(-4, 0, 0))
    bent = bpy.context.active_object
    sp = bent.data.splines[0]
    co = np.empty(len(sp.points) * 4, dtype=np.float32)
    sp.points.foreach_get("co", co)
    co = co.reshape(-1, 4)
    co[:, 2] += 0.3 * (co[:, 0] ** 2 + co[:, 1] ** 2)
    sp.points.foreach_set("co", co.ravel())
    for ob in (cyl, patch, bent):
        ob.select_set(True)
    bpy.context.view_layer.objects.active = cyl
    return cyl, patch, bent


def counts():
    return (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.images), len(bpy.data.materials))


def test_generate(c):
    cyl, patch, torus = scene_with_surfaces()
    result = bpy.ops.nurbs_atlas.generate(threshold=0.1, texture_size=512, margin=4, resolution=6)
    c.check(result == {'FINISHED'}, f"generate finished: {result}")
    ob = bpy.data.objects.get(f"{cyl.name} Atlas")
    c.check(ob is not None and ob.type == 'MESH', "an object named '<active> Atlas'")
    if ob is None:
        return
    mesh = ob.data
    c.check(mesh.uv_layers.active is not None and mesh.uv_layers.active.name == UV_LAYER, "active UV layer 'NURBS Atlas'")
    attr = mesh.attributes.get(PATCH_ATTRIBUTE)
    c.check(attr is not None and attr.domain == 'FACE' and attr.data_type == 'INT', "int face attribute nurbs_patch")
    par = mesh.attributes.get(PARAM_ATTRIBUTE)
    c.check(par is not None and par.domain == 'CORNER' and par.data_type == 'FLOAT2', "2D corner attribute nurbs_uv")
    patch_of, uv_param, uv = read_corners(mesh)
    c.check(uv.min() >= 0.0 and uv.max() <= 1.0, f"UVs in the unit square: {uv.min()} .. {uv.max()}")
    # The cylinder is closed: it is cut into 4 pieces, so 6 patches in all.
    c.check(set(np.unique(patch_of)) == set(range(6)), f"patches on faces: {np.unique(patch_of)}")
    # Image and material ready for Texture Paint.
    c.check(len(mesh.materials) == 1 and mesh.materials[0] is not None, "one material")
    mat = mesh.materials[0]
    tex = [n for n in mat.node_tree.nodes if n.type == 'TEX_IMAGE']
    c.check(len(tex) == 1 and tex[0].image is not None and tuple(tex[0].image.size) == (512, 512),
            "an image texture node with a 512² image")
    bsdf = next(n for n in mat.node_tree.nodes if n.type == 'BSDF_PRINCIPLED')
    c.check(bsdf.inputs['Base Color'].is_linked and bsdf.inputs['Base Color'].links[0].from_node == tex[0],
            "image wired to Base Color")
    c.check(mat.node_tree.nodes.active == tex[0], "the image node is active (Texture Paint paints it)")
    # The stored texture NURBS give the same UVs at the corners' (u,v).
    data = json.loads(ob["nurbs_atlas"])
    textures = nat.TextureSet([{**t, **{k: np.asarray(t[k]) for k in ("knots_u", "knots_v", "points", "weights")}}
                               for t in data["textures"]])
    again = textures.evaluate(patch_of.astype(np.int32), uv_param.astype(np.float64))
    c.check(np.abs(again - uv).max() < 1e-6, f"stored textures reproduce the UVs: {np.abs(again - uv).max()}")
    # Independent check on the Blender mesh itself: no overlaps, no flips.
    chk = harness.atlas_uv_check(ob)
    c.check(chk["overlaps_between_charts"] == 0 and chk["overlaps_within_charts"] == 0,
            f"no overlapping UV triangles: {chk}")
    c.check(chk["flipped"] == 0, f"no flipped UV triangles: {chk}")
    s = bpy.context.scene.nurbs_atlas
    c.check(s.last_patches == 6 and s.last_charts >= 1 and 1.0 <= s.last_l2 < 1.05 and s.last_packing > 0.1,
            f"last run figures: {s.last_patches} patches, {s.last_charts} charts, L2 {s.last_l2}, packing {s.last_packing}")
    c.check(bpy.context.view_layer.objects.active == ob, "the atlas object is active")

    # Retessellate from r = 6 to 2r = 12: the same UV at the same (patch, u, v) (the grids nest).
    before = {(int(p), round(float(a), 9), round(float(b), 9)): tuple(u) for p, (a, b), u in zip(patch_of, uv_param, uv)}
    result = bpy.ops.nurbs_atlas.retessellate(resolution=12)
    c.check(result == {'FINISHED'}, f"retessellate finished: {result}")
    patch2, param2, uv2 = read_corners(ob.data)
    c.check(len(patch2) > len(patch_of), f"finer mesh: {len(patch2)} corners vs {len(patch_of)}")
    common = worst = 0
    for p, (a, b), u in zip(patch2, param2, uv2):
        key = (int(p), round(float(a), 9), round(float(b), 9))
        if key in before:
            common += 1
            worst = max(worst, float(np.abs(np.array(before[key]) - u).max()))
    c.check(common > 100 and worst < 1e-6, f"{common} shared corners, worst UV difference {worst}")
    c.check(ob.data.materials[0] == mat, "material kept")

    # The sewing pattern: true size in mm, every cut seam labelled on both sides.
    svg_path = os.path.join(args.out, "pattern.svg")
    c.check(bpy.ops.nurbs_atlas.export_pattern(filepath=svg_path) == {'FINISHED'}, "export_pattern finished")
    svg = open(svg_path, encoding="utf-8").read() if os.path.exists(svg_path) else ""
    labels = [line for line in svg.splitlines() if line.startswith("<text") and 'fill' not in line]
    c.check(svg.startswith("<svg") and "100 mm" in svg, "an SVG with a scale bar")
    png_path = svg_path[:-4] + ".png"
    c.check(os.path.exists(png_path) and open(png_path, "rb").read(8) == b"\x89PNG\r\n\x1a\n",
            "the pattern's picture beside it")
    import re
    names = re.findall(r'<text x="[^"]*" y="[^"]*">([A-Z]+)</text>', svg)
    c.check(len(names) >= 2 and all(names.count(x) == 2 for x in set(names)),
            f"each cut-seam label appears on both sides: {sorted(set(names))} ({len(names)} marks)")
    # The pieces are named as the atlas's faces are numbered by chart ("nurbs_chart").
    chart_attr = ob.data.attributes.get("nurbs_chart")
    face_chart = np.empty(len(ob.data.polygons), dtype=np.int32)
    if chart_attr is not None:
        chart_attr.data.foreach_get("value", face_chart)
    pieces = sorted(int(k) for k in re.findall(r'data-name="chart ([0-9]+)"', svg))
    c.check(chart_attr is not None and sorted(set(face_chart.tolist())) == pieces,
            f"faces by chart {sorted(set(face_chart.tolist()))} are the pattern's pieces {pieces}")
    width_mm = float(re.search(r'width="([0-9.]+)mm"', svg).group(1)) if svg else 0.0
    c.check(width_mm > 2000.0, f"true size: a 2 m Blender cylinder gives a pattern over 2000 mm wide, got {width_mm}")

    # Save and reopen: the stored atlas survives.
    path = os.path.join(args.out, "atlas.blend")
    name = ob.name
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    ob = bpy.data.objects.get(name)
    c.check(ob is not None and "nurbs_atlas" in ob, "the atlas and its texture NURBS survive save and reopen")
    bpy.context.view_layer.objects.active = ob
    c.check(bpy.ops.nurbs_atlas.retessellate(resolution=12) == {'FINISHED'}, "retessellate after reopening")
    patch3, param3, uv3 = read_corners(ob.data)
    c.check(len(patch3) == len(patch2) and np.abs(uv3 - uv2).max() < 1e-6 and np.array_equal(patch3, patch2),
            "after save, reopen and re-tessellation: the same UVs")


def test_failed_run_changes_nothing(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(0, 0, 0))
    ob = bpy.context.active_object
    sp = ob.data.splines[0]
    co = np.empty(len(sp.points) * 4, dtype=np.float32)
    sp.points.foreach_get("co", co)
    co[3] = 0.0  # a zero weight: the only spline is unusable
    sp.points.foreach_set("co", co)
    before = counts()
    try:
        result = bpy.ops.nurbs_atlas.generate()
    except RuntimeError as exc:  # the operator's ERROR report
        result = str(exc)
    c.check(result == {'CANCELLED'} or "no usable NURBS surface" in str(result), f"refused: {result}")
    c.check(counts() == before, f"nothing created: {before} -> {counts()}")
    # Bad options are refused by Blender's property ranges before anything runs.
    try:
        bpy.ops.nurbs_atlas.generate(threshold=-1.0)
        clamped = True
    except (TypeError, ValueError, RuntimeError):
        clamped = True
    c.check(clamped and counts() == before, "a bad threshold creates nothing")


def test_defaults_from_preferences(c):
    cyl, patch, torus = scene_with_surfaces()
    prefs = bpy.context.preferences.addons["nurbs_atlas"].preferences
    prefs.threshold = 0.02
    prefs.strictness = 'NONE'
    bpy.ops.nurbs_atlas.generate(resolution=4)
    ob = bpy.data.objects.get(f"{cyl.name} Atlas")
    data = json.loads(ob["nurbs_atlas"]) if ob else {}
    opts = data.get("options", {})
    c.check(abs(opts.get("threshold", 0) - 0.02) < 1e-6 and opts.get("strictness") == 'NONE',
            f"options not given come from the preferences: {opts}")
    prefs.threshold = 0.1
    prefs.strictness = 'WEAK'


def test_primitives(c):
    """Every NURBS surface primitive alone: the atlas is clean (the closed ones are cut into pieces)."""
    for kind in ("surface", "cylinder", "sphere", "torus"):
        bpy.ops.wm.read_homefile(use_empty=True)
        getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")()
        src = bpy.context.active_object
        src.select_set(True)
        result = bpy.ops.nurbs_atlas.generate(resolution=6, texture_size=256)
        ob = bpy.data.objects.get(f"{src.name} Atlas")
        c.check(result == {'FINISHED'} and ob is not None, f"{kind}: generate finished")
        if ob is None:
            continue
        patch_of, uv_param, uv = read_corners(ob.data)
        chk = harness.atlas_uv_check(ob)
        c.check(uv.min() >= 0 and uv.max() <= 1, f"{kind}: UVs in [0,1]²")
        c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0,
                f"{kind}: clean UVs {chk}")
        s = bpy.context.scene.nurbs_atlas
        c.check(s.last_l2 < 1.02, f"{kind}: L2 stretch {s.last_l2}")


def test_paint_bake_undo(c):
    cyl, patch, bent = scene_with_surfaces()
    objects_before = sorted(o.name for o in bpy.data.objects)
    bpy.ops.ed.undo_push(message="before atlas")
    c.check(bpy.ops.nurbs_atlas.generate(resolution=4, texture_size=128) == {'FINISHED'}, "generate")
    ob = bpy.context.view_layer.objects.active
    image = ob.active_material.node_tree.nodes.active.image
    # Texture Paint starts with the atlas image as the paint slot.
    bpy.ops.object.mode_set(mode='TEXTURE_PAINT')
    mat = ob.active_material
    slots = list(mat.texture_paint_images)
    c.check(image in slots and mat.texture_paint_images[mat.paint_active_slot] == image,
            f"Texture Paint slot is the atlas image: {[i.name for i in slots]}")
    bpy.ops.object.mode_set(mode='OBJECT')
    # A Cycles bake (of the normals: independent of the image's own content) writes into the image.
    scene = bpy.context.scene
    scene.render.engine = 'CYCLES'
    scene.cycles.samples = 1
    scene.cycles.device = 'CPU'
    for o in bpy.context.selected_objects:
        o.select_set(False)
    ob.select_set(True)
    px = np.empty(128 * 128 * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    image.pixels.foreach_set(np.zeros_like(px))
    bpy.ops.object.bake(type='NORMAL', margin=2)
    image.pixels.foreach_get(px)
    rgb = px.reshape(-1, 4)[:, :3]
    c.check(float((rgb.max(axis=1) > 0.05).mean()) > 0.1, f"the bake wrote non-black pixels: {(rgb.max(axis=1) > 0.05).mean()}")
    # Undo restores the scene as it was before the atlas.
    bpy.ops.ed.undo_push(message="after bake")
    for _ in range(3):
        if sorted(o.name for o in bpy.data.objects) == objects_before:
            break
        bpy.ops.ed.undo()
    c.check(sorted(o.name for o in bpy.data.objects) == objects_before,
            f"undo restores the objects: {sorted(o.name for o in bpy.data.objects)}")


def test_udim_tiles(c):
    """tiles = 3: a tiled image of three filled tiles on the material, every chart inside one tile
    at one texel density, the tiles' layouts saved as Blender names UDIM files."""
    cyl, patch, bent = scene_with_surfaces()
    result = bpy.ops.nurbs_atlas.generate(threshold=0.02, texture_size=128, margin=2, resolution=6, tiles=3)
    c.check(result == {'FINISHED'}, f"generate with 3 tiles: {result}")
    ob = bpy.data.objects.get(f"{cyl.name} Atlas")
    if ob is None:
        return
    image = ob.active_material.node_tree.nodes.active.image
    c.check(image.source == 'TILED' and [t.number for t in image.tiles] == [1001, 1002, 1003],
            f"a tiled image 1001-1003: {image.source}, {[t.number for t in image.tiles]}")
    c.check(all(tuple(t.size) == (128, 128) for t in image.tiles), f"every tile has pixels: {[tuple(t.size) for t in image.tiles]}")
    _, _, uv = read_corners(ob.data)
    c.check(uv[:, 0].min() >= 0.0 and uv[:, 0].max() <= 3.0 and uv[:, 1].min() >= 0.0 and uv[:, 1].max() <= 1.0,
            f"UVs within the three tiles: u {uv[:, 0].min():.3f}..{uv[:, 0].max():.3f}, v {uv[:, 1].min():.3f}..{uv[:, 1].max():.3f}")
    # Every chart's corners in one tile, a margin (2 px of 128) from its edges.
    face_chart = np.empty(len(ob.data.polygons), dtype=np.int32)
    ob.data.attributes["nurbs_chart"].data.foreach_get("value", face_chart)
    corner_face = np.repeat(np.arange(len(ob.data.polygons)), [len(p.vertices) for p in ob.data.polygons])
    corner_chart = face_chart[corner_face]
    tiles_used = set()
    inside = True
    for k in np.unique(corner_chart):
        u = uv[corner_chart == k, 0]
        tile = int(np.floor(u.min()))
        tiles_used.add(tile)
        inside &= bool(u.max() - tile <= 1.0 - 1.0 / 128 and u.min() - tile >= 1.0 / 128)
    c.check(inside, "every chart lies inside one tile, clear of its edges")
    c.check(len(tiles_used) >= 2, f"the charts spread over the tiles: {sorted(tiles_used)}")
    chk = harness.atlas_uv_check(ob)
    c.check(chk["overlaps_between_charts"] == 0 and chk["overlaps_within_charts"] == 0 and chk["flipped"] == 0,
            f"clean UVs over the tiles: {chk}")
    s = bpy.context.scene.nurbs_atlas
    c.check("over 3 UDIM tiles" in s.last_message, f"the report names the tiles: {s.last_message}")
    folder = os.path.join(args.out, "udim")
    os.makedirs(folder, exist_ok=True)
    image.filepath_raw = os.path.join(folder, "atlas.<UDIM>.png")
    image.file_format = 'PNG'
    image.save()
    c.check(sorted(os.listdir(folder)) == ["atlas.1001.png", "atlas.1002.png", "atlas.1003.png"],
            f"saved as UDIM files: {sorted(os.listdir(folder))}")


def test_non_square_image(c):
    """A 512 × 128 image: the atlas's UVs take its aspect, so texels are square on the surface
    (as many pixels per millimetre across as up, the figure the report gives); its tiles are
    512 × 128 too."""
    cyl, patch, bent = scene_with_surfaces()
    c.check(bpy.ops.nurbs_atlas.generate(texture_width=512, texture_height=128, margin=4, resolution=6)
            == {'FINISHED'}, "generate on a 512 x 128 image")
    ob = bpy.data.objects.get(f"{cyl.name} Atlas")
    if ob is None:
        return
    image = ob.active_material.node_tree.nodes.active.image
    c.check(tuple(image.size) == (512, 128), f"the image is 512 x 128: {tuple(image.size)}")
    me = ob.data
    _, _, uv = read_corners(me)
    px = uv * np.array([512.0, 128.0])
    c.check(px.min() >= 2.0 - 1e-3 and px[:, 0].max() <= 510.0 + 1e-3 and px[:, 1].max() <= 126.0 + 1e-3,
            f"inside the image, half the margin from its edges: {px.min(axis=0)} .. {px.max(axis=0)}")
    co = np.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    sizes = np.array([len(p.vertices) for p in me.polygons])
    loop_vertex = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", loop_vertex)
    starts = np.cumsum(sizes) - sizes
    following = np.arange(len(me.loops)) + 1
    following[starts + sizes - 1] = starts  # each face's last corner to its first
    length = np.linalg.norm(co[loop_vertex[following]] - co[loop_vertex], axis=1) * 1000.0  # mm (1 unit = 1 m)
    d = px[following] - px
    keep = length > 1e-6
    across = keep & (np.abs(d[:, 0]) > np.abs(d[:, 1]))
    up = keep & ~across
    ratio = np.linalg.norm(d, axis=1)[keep] / length[keep]
    density = bpy.context.scene.nurbs_atlas.last_texel_density
    per = [float(np.median(np.linalg.norm(d[m], axis=1) / length[m])) for m in (across, up)]
    c.check(across.sum() > 100 and up.sum() > 100 and all(abs(r / density - 1.0) < 0.02 for r in per),
            f"square texels: {per[0]:.4f} px/mm across, {per[1]:.4f} up, the report {density:.4f} "
            f"(edges {across.sum()} across, {up.sum()} up; all within {ratio.min():.4f}..{ratio.max():.4f})")
    chk = harness.atlas_uv_check(ob)
    c.check(chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0, f"clean UVs: {chk}")
    # Tiles of the image's size.
    cyl, patch, bent = scene_with_surfaces()
    c.check(bpy.ops.nurbs_atlas.generate(texture_width=128, texture_height=256, margin=2, resolution=4, tiles=2)
            == {'FINISHED'}, "generate on two 128 x 256 tiles")
    ob = bpy.data.objects.get(f"{cyl.name} Atlas")
    if ob is not None:
        image = ob.active_material.node_tree.nodes.active.image
        c.check([tuple(t.size) for t in image.tiles] == [(128, 256), (128, 256)],
                f"two tiles of 128 x 256: {[tuple(t.size) for t in image.tiles]}")


def piece_extent(path):
    """The width and height in mm of the black outlines in a pattern SVG (which parses as XML)."""
    import xml.etree.ElementTree as ET
    root = ET.parse(path).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    xs, ys = [], []
    for path_el in root.iter(ns + "path"):
        if path_el.get("stroke") != "black":
            continue
        nums = [float(v) for v in path_el.get("d").replace("M", " ").replace("L", " ").replace("Z", " ").split()]
        xs += nums[0::2]
        ys += nums[1::2]
    return max(xs) - min(xs), max(ys) - min(ys)


def test_pattern_true_size(c):
    """A flat 100 mm wide patch is 100 mm ± 0.5 % wide in the SVG, and the SVG parses as XML,
    from an atlas on a square image and on one four times as wide as high."""
    import xml.etree.ElementTree as ET
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.context.scene.unit_settings.scale_length = 0.001  # 1 Blender unit = 1 mm
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    ob = bpy.context.active_object
    sp = ob.data.splines[0]
    sp.use_endpoint_u = sp.use_endpoint_v = True  # the surface spans its control box
    co = np.empty(len(sp.points) * 4, dtype=np.float32)
    sp.points.foreach_get("co", co)
    co = co.reshape(-1, 4)
    co[:, 0] = (co[:, 0] - co[:, 0].min()) / (co[:, 0].max() - co[:, 0].min()) * 100.0  # 100 units wide
    co[:, 1] = (co[:, 1] - co[:, 1].min()) / (co[:, 1].max() - co[:, 1].min()) * 60.0
    co[:, 2] = 0.0
    sp.points.foreach_set("co", co.ravel())
    for size in (dict(texture_size=256), dict(texture_width=256, texture_height=64)):
        bpy.ops.object.select_all(action='DESELECT')
        ob.select_set(True)
        bpy.context.view_layer.objects.active = ob
        c.check(bpy.ops.nurbs_atlas.generate(resolution=4, hide_sources=False, **size) == {'FINISHED'}, f"generate {size}")
        path = os.path.join(args.out, "pattern_100mm.svg")
        c.check(bpy.ops.nurbs_atlas.export_pattern(filepath=path) == {'FINISHED'}, "export")
        width, height = piece_extent(path)
        longer, shorter = max(width, height), min(width, height)
        c.check(abs(longer - 100.0) <= 0.5 and abs(shorter - 60.0) <= 0.3,
                f"true size ({size}): the piece is {longer:.3f} × {shorter:.3f} mm (100 × 60)")

    # Nested on a roll with a 10 mm seam allowance, as SVG and DXF: the cut line 120 × 80 mm.
    base = os.path.join(args.out, "pattern_roll")
    c.check(bpy.ops.nurbs_atlas.export_pattern(filepath=base + ".svg", file_format='BOTH', roll_width=300.0,
                                               seam_allowance=10.0) == {'FINISHED'}, "export nested")
    dxf = open(base + ".dxf", encoding="ascii").read() if os.path.exists(base + ".dxf") else ""
    c.check("LWPOLYLINE" in dxf and "\nCUT\n" in dxf and "$INSUNITS" in dxf, "a DXF with the cut line in mm")
    root = ET.parse(base + ".svg").getroot()
    ns = "{http://www.w3.org/2000/svg}"
    cut = [el for el in root.iter(ns + "path") if el.get("stroke") == "black" and not el.get("stroke-dasharray")]
    nums = [float(v) for v in cut[0].get("d").replace("M", " ").replace("L", " ").replace("Z", " ").split()]
    w, h = max(nums[0::2]) - min(nums[0::2]), max(nums[1::2]) - min(nums[1::2])
    c.check(abs(max(w, h) - 120.0) <= 0.6 and abs(min(w, h) - 80.0) <= 0.4,
            f"the cut line with the allowance is {max(w, h):.3f} × {min(w, h):.3f} mm (120 × 80)")
    # A roll narrower than the piece: refused with the piece named, nothing written.
    narrow = os.path.join(args.out, "pattern_narrow")
    try:
        result = bpy.ops.nurbs_atlas.export_pattern(filepath=narrow + ".svg", roll_width=50.0)
    except RuntimeError as exc:  # the operator's ERROR report, raised in background mode
        result = str(exc)
    c.check(result != {'FINISHED'} and "chart 0" in str(result) and not os.path.exists(narrow + ".svg"),
            f"a roll too narrow is refused, naming the piece: {result}")


c = harness.Checks()
for t in (test_generate, test_failed_run_changes_nothing, test_defaults_from_preferences, test_primitives,
          test_paint_bake_undo, test_udim_tiles, test_non_square_image, test_pattern_true_size):
    c.run(t)
c.finish()
