"""Texture Paint in Blender's real window (run on a virtual screen: Xvfb): on the atlases of
the NURBS torus, sphere and cylinder, Suzanne (subdivision limit), an imported STEP part and the
closed-face model (sphere, torus, cone, cut cylinder) imported from STEP, a
stroke on the side the user sees lands in the texels of the face under the brush, with
Texture Paint's default settings (back faces culled), and leaves the far side's texels as
they were; on Suzanne's atlas over 4 UDIM tiles, a stroke on a face of tile 1003 changes
that tile's texels only. Run as: blender --factory-startup --python test_paint.py -- --addon-dir DIR
(a window, not -b); exits with 0 when every check passed."""

import os
import sys

import bpy
import numpy as np
from bpy_extras import view3d_utils
from mathutils import Vector, Euler
from mathutils.bvhtree import BVHTree

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ADDON = os.path.abspath(argv[argv.index("--addon-dir") + 1]) if "--addon-dir" in argv else \
    os.path.join(os.path.dirname(__file__), "..", "..", "addon")
sys.path.insert(0, ADDON)
import addon_utils  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from window_run import check, fail, run, view3d  # noqa: E402

SIZE = 256


def texels_of(uv_tri, size):
    """Texel indices (row-major) whose centres lie inside one UV triangle."""
    lo = np.floor(uv_tri.min(axis=0) * size).astype(int)
    hi = np.ceil(uv_tri.max(axis=0) * size).astype(int)
    out = []
    a, b, c = uv_tri
    den = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    if abs(den) < 1e-14:
        return out
    for y in range(max(lo[1], 0), min(hi[1], size)):
        for x in range(max(lo[0], 0), min(hi[0], size)):
            p = ((x + 0.5) / size, (y + 0.5) / size)
            l1 = ((b[0] - p[0]) * (c[1] - p[1]) - (c[0] - p[0]) * (b[1] - p[1])) / den
            l2 = ((c[0] - p[0]) * (a[1] - p[1]) - (a[0] - p[0]) * (c[1] - p[1])) / den
            if l1 >= 0 and l2 >= 0 and l1 + l2 <= 1:
                out.append(y * size + x)
    return out


def stroke_at(win, area, region, mouse):
    """A short Texture Paint stroke (five samples, 2 px apart) starting at `mouse`."""
    stroke = []
    for k in range(5):
        m = (mouse.x + 2 * k, mouse.y)
        stroke.append({"name": "", "location": (0, 0, 0), "mouse": m, "mouse_event": m, "pen_flip": False,
                       "is_start": k == 0, "pressure": 1.0, "size": 12.0, "time": float(k), "x_tilt": 0.0,
                       "y_tilt": 0.0})
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.paint.image_paint('EXEC_DEFAULT', stroke=stroke)


def make_source(kind):
    """A source object of `kind` in a new scene (generator: yields while the CAD import runs)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    win, area, region = view3d()
    with bpy.context.temp_override(window=win, area=area, region=region):
        if kind in ("torus", "sphere", "cylinder"):
            getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")()
        elif kind in ("suzanne", "UDIM tiles"):
            bpy.ops.mesh.primitive_monkey_add()
            bpy.context.active_object.modifiers.new("Subdivision", 'SUBSURF').levels = 2
        else:  # an imported STEP model: the import runs in the background with a window
            from nurbs_atlas.core.native import native
            path = os.path.join(bpy.app.tempdir or "/tmp", "paint_part.step")
            if kind == "STEP part":
                native().write_cad_demo_part(path)
            else:  # the closed faces (a sphere's poles, the cone's apex), cut into quarter turns
                native().write_cad_closed_faces(path)
            bpy.ops.import_scene.nurbs_atlas_cad('EXEC_DEFAULT', filepath=path)
    for _ in range(600):
        ob = bpy.context.view_layer.objects.active
        if ob is not None:
            return ob
        yield
    raise RuntimeError(f"{kind}: no source object")


def paint_case(kind, src):
    win, area, region = view3d()
    src.select_set(True)
    bpy.context.view_layer.objects.active = src
    with bpy.context.temp_override(window=win, area=area, region=region, active_object=src, selected_objects=[src]):
        assert bpy.ops.nurbs_atlas.generate('EXEC_DEFAULT', texture_size=SIZE, resolution=6) == {'FINISHED'}
    atlas = bpy.data.objects[f"{src.name} Atlas"]
    src.hide_set(True)
    image = atlas.active_material.node_tree.nodes.active.image
    before = np.empty(SIZE * SIZE * 4, dtype=np.float32)
    image.pixels.foreach_get(before)
    # Look at the object from a tilted front view; at the closed-face model's sphere from
    # above, its pole in the middle of the view.
    r3d = area.spaces.active.region_3d
    r3d.view_perspective = 'PERSP'
    r3d.view_rotation = Vector((0.82, 0.42, 0.17, 0.35)).normalized()
    corners = [atlas.matrix_world @ Vector(c) for c in atlas.bound_box]
    if kind == "STEP closed faces":
        r3d.view_rotation = Euler((0.5, 0.0, 0.4)).to_quaternion()
        corners = [atlas.matrix_world @ Vector(c) for c in ((-0.01, -0.01, -0.01), (0.01, 0.01, 0.01))] * 4
    centre = sum(corners, Vector()) / 8.0
    r3d.view_location = centre
    r3d.view_distance = 3.0 * max((c - centre).length for c in corners)
    r3d.update()  # the view matrices, before the next redraw
    bpy.context.view_layer.objects.active = atlas
    atlas.select_set(True)
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.object.mode_set(mode='TEXTURE_PAINT')
    bpy.context.view_layer.update()
    settings = bpy.context.scene.tool_settings.image_paint
    brush = settings.brush
    brush.color = (1.0, 0.0, 0.0)
    brush.strength = 1.0
    bpy.context.scene.tool_settings.unified_paint_settings.size = 12
    bpy.context.scene.tool_settings.unified_paint_settings.use_unified_size = True
    check(settings.use_backface_culling, f"{kind}: Texture Paint culls back faces (its default)")
    # What the user sees at the middle of the view: the first surface a ray from the eye
    # hits (whichever way its faces are wound), and the far side: the next hit behind it.
    me = atlas.data
    tree = BVHTree.FromPolygons([v.co for v in me.vertices], [tuple(p.vertices) for p in me.polygons])
    hit = None
    for dx, dy in ((17, 11), (-40, 25), (30, -45), (-60, -20), (70, 50)):  # off the centre (a part's hole)
        mouse = Vector((region.width * 0.5 + dx, region.height * 0.5 + dy))
        origin = view3d_utils.region_2d_to_origin_3d(region, r3d, mouse)
        ray = view3d_utils.region_2d_to_vector_3d(region, r3d, mouse).normalized()
        hit, _, front_index, _ = tree.ray_cast(origin, ray)
        if hit is not None:
            break
    check(hit is not None, f"{kind}: the view's middle shows the surface")
    if hit is None:
        return
    hit2, _, back_index, _ = tree.ray_cast(hit + 1e-4 * ray, ray)
    best = me.polygons[front_index]
    behind = me.polygons[back_index] if hit2 is not None else None
    stroke_at(win, area, region, mouse)
    after = np.empty_like(before)
    image.pixels.foreach_get(after)
    changed = set(np.nonzero(np.abs(after - before).reshape(-1, 4).max(axis=1) > 0.05)[0].tolist())
    uv = np.empty(2 * len(me.loops), dtype=np.float32)
    me.uv_layers["NURBS Atlas"].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2).astype(np.float64)
    front = set(texels_of(uv[list(best.loop_indices)], SIZE))
    check(len(changed) > 0, f"{kind}: the stroke changed texels")
    check(len(front & changed) > 0, f"{kind}: texels of the face under the brush painted "
                                     f"({len(front & changed)} of {len(front)}; {len(changed)} changed)")
    if behind is not None:
        back = set(texels_of(uv[list(behind.loop_indices)], SIZE))
        check(len(back & changed) == 0, f"{kind}: the far side's face unpainted ({len(back & changed)} of {len(back)})")
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.object.mode_set(mode='OBJECT')


def tile_pixels(image, folder):
    """Each tile's pixels (number → RGBA array), through the UDIM files Blender saves."""
    os.makedirs(folder, exist_ok=True)
    image.filepath_raw = os.path.join(folder, "tile.<UDIM>.png")
    image.file_format = 'PNG'
    image.save()
    out = {}
    for t in image.tiles:
        im = bpy.data.images.load(os.path.join(folder, f"tile.{t.number}.png"))
        px = np.empty(len(im.pixels), dtype=np.float32)
        im.pixels.foreach_get(px)
        out[t.number] = px.reshape(-1, 4)
        bpy.data.images.remove(im)
    return out


def udim_case(src):
    """An atlas over 4 UDIM tiles: a stroke on a face whose chart lies in tile 1003 changes
    texels of that tile's image only."""
    kind = "UDIM tiles"
    win, area, region = view3d()
    src.select_set(True)
    bpy.context.view_layer.objects.active = src
    with bpy.context.temp_override(window=win, area=area, region=region, active_object=src, selected_objects=[src]):
        assert bpy.ops.nurbs_atlas.generate('EXEC_DEFAULT', texture_size=SIZE, resolution=6, tiles=4) == {'FINISHED'}
    atlas = bpy.data.objects[f"{src.name} Atlas"]
    src.hide_set(True)
    image = atlas.active_material.node_tree.nodes.active.image
    check(image.source == 'TILED' and len(image.tiles) == 4, f"{kind}: a tiled image of 4 tiles")
    me = atlas.data
    uv = np.empty(2 * len(me.loops), dtype=np.float32)
    me.uv_layers["NURBS Atlas"].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2)
    tree = BVHTree.FromPolygons([v.co for v in me.vertices], [tuple(p.vertices) for p in me.polygons])
    r3d = area.spaces.active.region_3d
    r3d.view_perspective = 'PERSP'
    # Faces of tile 1003, largest first: the view looks at one straight on, along its normal,
    # until the face under the middle of the view is one of tile 1003.
    in_tile = [p for p in me.polygons if all(2.0 <= uv[i, 0] < 3.0 for i in p.loop_indices)]
    check(len(in_tile) > 0, f"{kind}: tile 1003 holds faces")
    target = None
    mouse = Vector((region.width * 0.5, region.height * 0.5))
    for face in sorted(in_tile, key=lambda p: -p.area)[:20]:
        centre = atlas.matrix_world @ face.center
        normal = (atlas.matrix_world.to_3x3() @ face.normal).normalized()
        r3d.view_rotation = Vector((0.0, 0.0, 1.0)).rotation_difference(normal)
        r3d.view_location = centre
        r3d.view_distance = 12.0 * max(face.area, 1e-8) ** 0.5
        r3d.update()
        origin = view3d_utils.region_2d_to_origin_3d(region, r3d, mouse)
        ray = view3d_utils.region_2d_to_vector_3d(region, r3d, mouse).normalized()
        hit, _, index, _ = tree.ray_cast(atlas.matrix_world.inverted() @ origin,
                                         (atlas.matrix_world.inverted().to_3x3() @ ray).normalized())
        if hit is not None and all(2.0 <= uv[i, 0] < 3.0 for i in me.polygons[index].loop_indices):
            target = me.polygons[index]
            break
    check(target is not None, f"{kind}: a view onto a face of tile 1003")
    if target is None:
        return
    bpy.context.view_layer.objects.active = atlas
    atlas.select_set(True)
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.object.mode_set(mode='TEXTURE_PAINT')
    bpy.context.view_layer.update()
    brush = bpy.context.scene.tool_settings.image_paint.brush
    brush.color = (1.0, 0.0, 0.0)
    brush.strength = 1.0
    bpy.context.scene.tool_settings.unified_paint_settings.size = 12
    before = tile_pixels(image, os.path.join(bpy.app.tempdir or "/tmp", "udim_before"))
    stroke_at(win, area, region, mouse)
    after = tile_pixels(image, os.path.join(bpy.app.tempdir or "/tmp", "udim_after"))
    changed = {n: int((np.abs(after[n] - before[n]).max(axis=1) > 0.05).sum()) for n in before}
    print(f"{kind}: texels changed per tile {changed}", flush=True)
    check(changed.get(1003, 0) > 0, f"{kind}: the stroke changed texels of tile 1003 ({changed})")
    check(all(v == 0 for n, v in changed.items() if n != 1003), f"{kind}: and of no other tile ({changed})")
    with bpy.context.temp_override(window=win, area=area, region=region):
        bpy.ops.object.mode_set(mode='OBJECT')


def cases():
    addon_utils.enable("nurbs_atlas", default_set=True)
    for kind in ("torus", "sphere", "cylinder", "suzanne", "STEP part", "STEP closed faces", "UDIM tiles"):
        try:
            maker = make_source(kind)
            while True:
                try:
                    next(maker)
                    yield
                except StopIteration as done:
                    src = done.value
                    break
            if kind == "UDIM tiles":
                udim_case(src)
            else:
                paint_case(kind, src)
        except Exception:
            fail(kind)
        yield


run(cases())
