"""Subdivision surfaces in Blender: Generate Atlas on MESH objects (a cube, Suzanne, a
subdivided plane with open boundaries, one with a creased edge) — the atlas of their
Catmull–Clark limit surface through OpenSubdiv, checked independently for overlaps, every
chart a union of whole patches; UVs at one limit point equal across levels 1, 2 and 3;
our limit positions against Blender's own Subdivision Surface modifier (limit surface on)
at level 3."""

import json
import os
import sys

import bpy
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.mesh_out import read_corners  # noqa: E402
from nurbs_atlas.core import model_store  # noqa: E402
from nurbs_atlas.core.native import native  # noqa: E402

nat = native()


def _select(ob):
    bpy.ops.object.select_all(action='DESELECT')
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob


def _generate(c, ob, what, **kw):
    _select(ob)
    before = set(bpy.data.objects)
    ok = bpy.ops.nurbs_atlas.generate(texture_size=512, **kw) == {'FINISHED'}
    c.check(ok, f"{what}: generate finished")
    made = [o for o in bpy.data.objects if o not in before]
    return made[0] if made else None


def _clean(c, atlas, what):
    chk = harness.atlas_uv_check(atlas)
    c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0,
            f"{what}: no overlap, no flipped triangle: {chk}")
    c.check(chk["max_seam_gap"] <= 1e-3, f"{what}: sewn patches meet in UV: {chk}")
    data = json.loads(atlas["nurbs_atlas"])
    n = len(data["textures"])
    c.check(sorted(p for m in data["charts"] for p in m) == list(range(n)), f"{what}: charts of whole patches")
    return data


def _corner_uvs(atlas):
    """{(patch, u, v) rounded: uv} of an atlas mesh."""
    patch, param, uv = read_corners(atlas.data)
    key = np.column_stack([patch, np.round(param * 4096).astype(np.int64)])
    out = {}
    for k, w in zip(map(tuple, key), uv):
        out[k] = w
    return out


def _limit_distance(c, ob, atlas, what):
    """Blender's own subdivision (level 3, limit surface on) against our limit surface:
    the largest distance of its vertices from a fine tessellation of our patches."""
    mod = ob.modifiers.new("Subdivision", 'SUBSURF')
    mod.levels = 3
    mod.use_limit_surface = True
    mod.quality = 6
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    me = ev.to_mesh()
    co = np.empty(3 * len(me.vertices), dtype=np.float32)
    me.vertices.foreach_get("co", co)
    m = np.array(ob.matrix_world)
    blender_pts = co.reshape(-1, 3).astype(np.float64) @ m[:3, :3].T + m[:3, 3]
    ev.to_mesh_clear()
    ob.modifiers.remove(mod)
    model, _, _ = model_store.load(atlas["nurbs_atlas"])
    t = nat.tessellate_uniform(model, 32)
    # Plain Python numbers: Blender 3.4 crashes on numpy integers in the polygon list.
    bvh = BVHTree.FromPolygons(np.asarray(t["positions"]).tolist(), np.asarray(t["triangles"]).tolist())
    worst = max(bvh.find_nearest(Vector(p))[3] for p in blender_pts)
    extent = float(np.linalg.norm(blender_pts.max(axis=0) - blender_pts.min(axis=0)))
    print(f"{what}: Blender's level-3 limit vertices lie within {worst / extent:.2e} of the size of ours")
    c.check(worst <= 1e-3 * extent, f"{what}: limit within 1e-3 of Blender's level 3: {worst / extent:.2e} of the size")
    return worst / extent


def test_cube(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(size=2)
    cube = bpy.context.active_object
    atlas = _generate(c, cube, "cube", subd_level=3, mesh_surface='LIMIT')
    if atlas is None:
        return
    data = _clean(c, atlas, "cube")
    c.check(len(data["textures"]) == 6, f"cube: one patch per face: {len(data['textures'])}")
    c.check(data["figures"]["l2_stretch"] < 1.05, f"cube: L2 stretch {data['figures']['l2_stretch']:.4f}")
    _limit_distance(c, cube, atlas, "cube")
    # Levels: the same UV at the same limit point.
    uvs = {}
    for level in (1, 2, 3):
        _select(atlas)
        c.check(bpy.ops.nurbs_atlas.retessellate(subd_level=level) == {'FINISHED'}, f"retessellate at level {level}")
        c.check(len(atlas.data.polygons) == 6 * 2 * 4 ** level, f"level {level}: {len(atlas.data.polygons)} triangles")
        uvs[level] = _corner_uvs(atlas)
    common = set(uvs[1]) & set(uvs[2]) & set(uvs[3])
    c.check(len(common) >= 6 * 9, f"levels share the level-1 points: {len(common)}")
    worst = max(max(np.abs(uvs[1][k] - uvs[2][k]).max(), np.abs(uvs[1][k] - uvs[3][k]).max()) for k in common)
    c.check(worst <= 1e-5, f"UVs agree across levels 1, 2, 3: {worst:.2e}")


def test_suzanne(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_monkey_add()
    monkey = bpy.context.active_object
    mod = monkey.modifiers.new("Subdivision", 'SUBSURF')
    mod.levels = 2
    atlas = _generate(c, monkey, "Suzanne")
    monkey.modifiers.remove(mod)
    if atlas is None:
        return
    # Regression (issue 7): Suzanne kept 2-3 overlapping triangle pairs within charts, thin
    # wedges where a fan of sewn patches around a vertex adds up to more than a full turn;
    # the outline test now has a vertex at every spring point and a band of the sewn gap.
    chk = harness.atlas_uv_check(atlas)
    c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0,
            f"Suzanne: no overlap, no flip: {chk}")
    c.check(chk["max_seam_gap"] <= 1e-3, f"Suzanne: sewn patches meet in UV: {chk}")
    data = json.loads(atlas["nurbs_atlas"])
    c.check(sorted(p for m in data["charts"] for p in m) == list(range(len(data["textures"]))),
            "Suzanne: charts of whole patches")
    # One patch per quad, and one per corner of every other face (Suzanne has triangles).
    sizes = np.empty(len(monkey.data.polygons), dtype=np.int32)
    monkey.data.polygons.foreach_get("loop_total", sizes)
    ptex = int(np.where(sizes == 4, 1, sizes).sum())
    c.check(len(data["textures"]) == ptex, f"Suzanne: one patch per ptex face: {len(data['textures'])} == {ptex}")
    c.check(data["groups"][0]["level"] == 2, "the modifier's level is the atlas mesh's")
    quads = int(np.where(sizes == 4, 16, 4 * sizes).sum())  # 4x4 per quad, 2x2 per corner of another face
    c.check(len(atlas.data.polygons) == 2 * quads, f"level 2 as Blender subdivides: {len(atlas.data.polygons)} == {2 * quads}")
    print("Suzanne:", data["figures"])
    _limit_distance(c, monkey, atlas, "Suzanne")


def test_plain_mesh_as_it_is(c):
    """A mesh without a Subdivision Surface modifier is unwrapped as it is: the default cube
    stays a 2 m cube of its own 6 faces (not its 1.68 m limit ball), a triangle and an n-gon
    are split at their centre as subdivision's first level would, and Limit Surface still
    gives the ball."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(size=2)
    cube = bpy.context.active_object
    # In place, as an unwrap: the UV layer on the cube itself, no new object.
    before = set(bpy.data.objects)
    _select(cube)
    c.check(bpy.ops.nurbs_atlas.generate(texture_size=256) == {'FINISHED'}, "plain cube in place: generate")
    c.check(set(bpy.data.objects) == before and not cube.hide_get(), "in place: no new object, the cube shown")
    uv_layer = cube.data.uv_layers.active
    c.check(uv_layer is not None and uv_layer.name == "NURBS Atlas", "in place: the NURBS Atlas UV layer is active")
    if uv_layer is not None and uv_layer.name == "NURBS Atlas":
        nl = len(cube.data.loops)
        uv = np.empty(2 * nl, dtype=np.float32)
        uv_layer.data.foreach_get("uv", uv)
        uv = uv.reshape(-1, 2).astype(np.float64)
        co = np.empty(3 * len(cube.data.vertices), dtype=np.float32)
        cube.data.vertices.foreach_get("co", co)
        vi = np.empty(nl, dtype=np.int32)
        cube.data.loops.foreach_get("vertex_index", vi)
        chart = np.empty(len(cube.data.polygons), dtype=np.int32)
        cube.data.attributes["nurbs_chart"].data.foreach_get("value", chart)
        # Each quad as two triangles of its own corners; UVs inside the square, none flipped or overlapping.
        tris = np.array([[4 * f, 4 * f + 1, 4 * f + 2] for f in range(6)] + [[4 * f, 4 * f + 2, 4 * f + 3] for f in range(6)],
                        dtype=np.int32)
        tri_face = np.concatenate([np.arange(6), np.arange(6)]).astype(np.int32)
        chk = native().uv_check(co.reshape(-1, 3).astype(np.float64)[vi], uv, tris, tri_face,
                                chart.astype(np.int32), None)
        c.check(uv.min() >= 0.0 and uv.max() <= 1.0 and chk["flipped"] == 0 and chk["overlaps_between_charts"] == 0
                and chk["overlaps_within_charts"] == 0, f"in place: UVs in the square, a clean layout: {chk}")
        # Each face keeps its shape: the UV area over the 3D area is the same on every face.
        a = uv[tris[:, 1]] - uv[tris[:, 0]]
        b = uv[tris[:, 2]] - uv[tris[:, 0]]
        area = 0.5 * np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        c.check(np.ptp(area) < 1e-3 * area.mean(), f"in place: every face as large in UV: {area}")
    c.check(len(cube.data.materials) == 1 and "Atlas" in cube.data.materials[0].name,
            "in place: a material to paint where the mesh had none")
    atlas = _generate(c, cube, "plain cube", in_place=False)
    if atlas is None:
        return
    data = _clean(c, atlas, "plain cube")
    co = np.empty(3 * len(atlas.data.vertices), dtype=np.float32)
    atlas.data.vertices.foreach_get("co", co)
    extent = co.reshape(-1, 3).max(axis=0) - co.reshape(-1, 3).min(axis=0)
    c.check(np.allclose(extent, 2.0, atol=1e-6), f"plain cube: the atlas is the 2 m cube: {extent}")
    c.check(len(data["textures"]) == 6 and len(atlas.data.polygons) == 12,
            f"plain cube: its 6 faces, as they are: {len(data['textures'])} patches, {len(atlas.data.polygons)} triangles")
    c.check(data["figures"]["l2_stretch"] < 1.0001, f"plain cube: flat faces flatten exactly: {data['figures']['l2_stretch']}")
    c.check(data["groups"][0].get("faceted") is True and data["groups"][0]["level"] == 0, "stored as faces, level 0")
    # A cone: triangles and an n-gon cap.
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cone_add(vertices=8)
    cone = bpy.context.active_object
    atlas = _generate(c, cone, "plain cone", in_place=False)
    if atlas is not None:
        data = _clean(c, atlas, "plain cone")
        c.check(len(data["textures"]) == 8 * 3 + 8, f"plain cone: 3 corners per triangle, 8 for the cap: {len(data['textures'])}")
    # The limit surface on request.
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(size=2)
    cube = bpy.context.active_object
    atlas = _generate(c, cube, "limit cube", mesh_surface='LIMIT', subd_level=2)
    if atlas is not None:
        co = np.empty(3 * len(atlas.data.vertices), dtype=np.float32)
        atlas.data.vertices.foreach_get("co", co)
        extent = co.reshape(-1, 3).max(axis=0) - co.reshape(-1, 3).min(axis=0)
        c.check(np.all(extent < 1.75), f"limit cube: the limit ball: {extent}")


def test_open_plane(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=3, size=2)
    plane = bpy.context.active_object
    # Bend it so that the limit is not flat.
    co = np.empty(3 * len(plane.data.vertices), dtype=np.float32)
    plane.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 2] = 0.3 * np.sin(2.0 * co[:, 0]) * np.cos(1.5 * co[:, 1])
    plane.data.vertices.foreach_set("co", co.ravel())
    plane.data.update()
    atlas = _generate(c, plane, "open plane", subd_level=3, mesh_surface='LIMIT')
    if atlas is None:
        return
    data = _clean(c, atlas, "open plane")
    c.check(len(data["charts"]) < len(data["textures"]), f"open plane: patches sewn: {len(data['charts'])} charts")
    _limit_distance(c, plane, atlas, "open plane")


def test_crease(c):
    """A fully creased edge loop: the limit keeps it sharp, and the atlas cuts it first."""
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_cube_add(size=2)
    cube = bpy.context.active_object
    crease = np.zeros(len(cube.data.edges), dtype=np.float32)
    ev = np.empty(2 * len(cube.data.edges), dtype=np.int32)
    cube.data.edges.foreach_get("vertices", ev)
    co = np.empty(3 * len(cube.data.vertices), dtype=np.float32)
    cube.data.vertices.foreach_get("co", co)
    z = co.reshape(-1, 3)[:, 2]
    e = ev.reshape(-1, 2)
    crease[(z[e[:, 0]] > 0) & (z[e[:, 1]] > 0)] = 1.0  # the four edges of the top face
    if bpy.app.version >= (4, 0, 0):  # edge creases became the "crease_edge" attribute
        cube.data.attributes.new("crease_edge", 'FLOAT', 'EDGE').data.foreach_set("value", crease)
    else:
        cube.data.edges.foreach_set("crease", crease)
    cube.data.update()
    atlas = _generate(c, cube, "creased cube", subd_level=3, mesh_surface='LIMIT')
    if atlas is None:
        return
    _clean(c, atlas, "creased cube")
    _limit_distance(c, cube, atlas, "creased cube")


def test_bad_mesh(c):
    """A mesh with no faces: a clear report, nothing added."""
    bpy.ops.wm.read_homefile(use_empty=True)
    me = bpy.data.meshes.new("points")
    me.vertices.add(3)
    ob = bpy.data.objects.new("points", me)
    bpy.context.collection.objects.link(ob)
    _select(ob)
    before = len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.images), len(bpy.data.materials)
    try:
        result = bpy.ops.nurbs_atlas.generate()
    except RuntimeError as exc:
        result = str(exc)
    c.check(result == {'CANCELLED'} or "points" in str(result), f"refused naming the object: {result}")
    c.check((len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.images), len(bpy.data.materials)) == before,
            "nothing added")


c = harness.Checks()
for t in (test_cube, test_suzanne, test_plain_mesh_as_it_is, test_open_plane, test_crease, test_bad_mesh):
    c.run(t)
c.finish()
