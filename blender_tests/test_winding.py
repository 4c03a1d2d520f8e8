"""Atlas faces wound as Blender winds the source: every atlas face's normal is compared with
Blender's own evaluated mesh of the source at the nearest point (NURBS surface primitives, a
random bumpy surface, the same surface under a mirroring transform, Suzanne's subdivision
limit), and an imported CAD part is consistently wound, outward, with its atlas agreeing.
Texture Paint culls back faces by default, so a reversed face takes paint on the far side."""

import os
import sys

import bpy
import numpy as np
from mathutils import Vector
from mathutils.bvhtree import BVHTree

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.core.native import native  # noqa: E402


def _world_tree(ob):
    """A BVH of Blender's evaluated mesh of `ob` in world space (its own winding)."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(dg)
    me = ev.to_mesh()
    m = ob.matrix_world
    verts = [m @ v.co for v in me.vertices]
    polys = [tuple(p.vertices) for p in me.polygons]
    # A mirroring transform turns every face over in world space; Blender shades it from the same side.
    if m.determinant() < 0:
        polys = [tuple(reversed(p)) for p in polys]
    ev.to_mesh_clear()
    return BVHTree.FromPolygons(verts, polys)


def _agreement(tree, mesh, step=1):
    """(faces whose normal agrees with the tree's nearest face, faces compared)."""
    n = len(mesh.polygons)
    nor = np.empty(3 * n, dtype=np.float32)
    cen = np.empty(3 * n, dtype=np.float32)
    mesh.polygons.foreach_get("normal", nor)
    mesh.polygons.foreach_get("center", cen)
    nor, cen = nor.reshape(-1, 3), cen.reshape(-1, 3)
    good = total = 0
    for i in range(0, n, step):
        loc, nrm, _, _ = tree.find_nearest(Vector(cen[i].tolist()))
        if loc is None:
            continue
        total += 1
        good += float(np.dot(nor[i], np.array(nrm))) > 0.0
    return good, total


def _generate(ob, **kw):
    bpy.ops.object.select_all(action='DESELECT')
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    before = set(bpy.data.objects)
    result = bpy.ops.nurbs_atlas.generate(texture_size=256, **kw)
    made = [o for o in bpy.data.objects if o not in before]
    return result, made[0] if made else None


def _check_against_source(c, src, what, **kw):
    tree = _world_tree(src)
    result, atlas = _generate(src, **kw)
    c.check(result == {'FINISHED'} and atlas is not None, f"{what}: generate finished")
    if atlas is None:
        return
    good, total = _agreement(tree, atlas.data, max(1, len(atlas.data.polygons) // 3000))
    c.check(total > 0 and good == total, f"{what}: atlas faces wound as Blender's: {good} of {total} agree")
    chk = harness.atlas_uv_check(atlas)
    c.check(chk["flipped"] == 0, f"{what}: no flipped UV triangle: {chk}")


def test_primitives(c):
    for kind in ("surface", "cylinder", "sphere", "torus"):
        bpy.ops.wm.read_homefile(use_empty=True)
        getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")()
        _check_against_source(c, bpy.context.active_object, kind, resolution=6)


def _bumpy_surface(seed):
    bpy.ops.surface.primitive_nurbs_surface_surface_add()
    ob = bpy.context.active_object
    spline = ob.data.splines[0]
    rng = np.random.default_rng(seed)
    co = np.empty(4 * len(spline.points), dtype=np.float32)
    spline.points.foreach_get("co", co)
    co = co.reshape(-1, 4)
    co[:, 2] += rng.uniform(-0.4, 0.4, len(co))
    co[:, 3] = rng.uniform(0.5, 2.0, len(co))
    spline.points.foreach_set("co", co.ravel())
    spline.order_u, spline.order_v = 3, 4
    ob.data.update_tag()
    return ob


def test_random_and_mirrored_surface(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    _check_against_source(c, _bumpy_surface(7), "random surface", resolution=6)
    bpy.ops.wm.read_homefile(use_empty=True)
    ob = _bumpy_surface(8)
    ob.scale = (-1.0, 1.0, 1.0)
    ob.rotation_euler = (0.3, 0.2, 0.1)
    bpy.context.view_layer.update()
    _check_against_source(c, ob, "mirrored random surface", resolution=6)


def test_suzanne(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.mesh.primitive_monkey_add()
    ob = bpy.context.active_object
    mod = ob.modifiers.new("Subdivision", 'SUBSURF')
    mod.levels = 2
    bpy.context.view_layer.update()
    _check_against_source(c, ob, "Suzanne (subdivision limit)")


def test_cad_part(c):
    """The embedded CAD part (a filleted, drilled block, closed): its imported mesh has no edge
    run twice the same way (consistent winding), encloses a positive volume (outward), and its
    atlas agrees with it face by face."""
    for kind in ("part", "knob"):
        bpy.ops.wm.read_homefile(use_empty=True)
        path = os.path.join(args.out, f"winding_{kind}.brep")
        (native().write_cad_demo_part if kind == "part" else native().write_cad_revolved_part)(path)
        c.check(bpy.ops.import_scene.nurbs_atlas_cad(filepath=path) == {'FINISHED'}, f"{kind}: imported")
        ob = bpy.context.active_object
        miswound = harness.miswound_edges(ob.data)
        c.check(miswound == 0, f"{kind}: imported mesh consistently wound ({miswound} edges run twice the same way)")
        c.check(harness.signed_volume(ob.data) > 0, f"{kind}: imported mesh faces outward (volume {harness.signed_volume(ob.data)})")
        _check_against_source(c, ob, f"{kind} atlas")


if __name__ == "__main__":
    checks = harness.Checks()
    for fn in (test_primitives, test_random_and_mirrored_surface, test_suzanne, test_cad_part):
        checks.run(fn)
    checks.finish()
