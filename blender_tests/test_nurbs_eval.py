"""Our NURBS evaluation against Blender's own to_mesh() on at least 50 surfaces:
every surface primitive, endpoint/bezier/cyclic in both directions, orders 2–6,
random weights, several splines in one object, rotated and scaled objects."""

import itertools
import math
import os
import random
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.extract import extract_surfaces  # noqa: E402
from nurbs_atlas.core.native import native  # noqa: E402

nat = native()
PRIMITIVES = ("surface", "cylinder", "sphere", "torus", "curve", "circle")
rng = random.Random(20261212)


def add_primitive(kind, location=(0, 0, 0)):
    getattr(bpy.ops.surface, f"primitive_nurbs_surface_{kind}_add")(location=location)
    return bpy.context.active_object


def randomise(ob, flags, rng):
    """flags: (endpoint_u, endpoint_v, bezier_u, bezier_v, cyclic_u, cyclic_v) or None to keep."""
    for sp in ob.data.splines:
        if flags is not None:
            sp.use_endpoint_u, sp.use_endpoint_v, sp.use_bezier_u, sp.use_bezier_v, sp.use_cyclic_u, sp.use_cyclic_v = flags
        sp.order_u = rng.randint(2, 6)
        sp.order_v = rng.randint(2, 6)
        sp.resolution_u = rng.randint(1, 4)
        sp.resolution_v = rng.randint(1, 4)
        n = len(sp.points)
        co = np.empty(n * 4, dtype=np.float32)
        sp.points.foreach_get("co", co)
        co = co.reshape(n, 4)
        co[:, :3] += np.array([rng.uniform(-0.2, 0.2) for _ in range(3 * n)], dtype=np.float32).reshape(n, 3)
        co[:, 3] = np.array([rng.uniform(0.3, 3.0) for _ in range(n)], dtype=np.float32)
        sp.points.foreach_set("co", co.ravel())
    ob.data.update_tag()


def ours(ob, ex):
    """World-space vertices in Blender's to_mesh() order, from our evaluation."""
    chunks = []
    for source, k in zip(ex.sources, range(ex.model.patch_count)):
        sp = ob.data.splines[source.index]
        tu = nat.tessellation_parameters(sp.point_count_u, sp.order_u, sp.use_cyclic_u, sp.use_endpoint_u,
                                         sp.use_bezier_u, sp.resolution_u)
        tv = nat.tessellation_parameters(sp.point_count_v, sp.order_v, sp.use_cyclic_v, sp.use_endpoint_v,
                                         sp.use_bezier_v, sp.resolution_v)
        uu, vv = np.meshgrid(tu, tv, indexing="ij")  # vertex iu*Nv + iv: v fastest
        uv = np.stack([uu.ravel(), vv.ravel()], axis=1)
        chunks.append(ex.model.surface(k).evaluate(uv)["points"])
    return np.concatenate(chunks) if chunks else np.zeros((0, 3))


def blenders(ob):
    deps = bpy.context.evaluated_depsgraph_get()
    ev = ob.evaluated_get(deps)
    me = ev.to_mesh()
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    ev.to_mesh_clear()
    co = co.astype(np.float64).reshape(-1, 3)
    m = np.array(ob.matrix_world)
    return co @ m[:3, :3].T + m[:3, 3]


compared = []


def compare(c, ob, label):
    ex = extract_surfaces([ob])
    rows = [sp for sp in ob.data.splines if min(sp.point_count_u, sp.point_count_v) < 2]
    if rows:
        # One-row splines are curves (Blender draws wires): skipped, each named with the reason.
        c.check(len([s for s in ex.skipped if s.kind == "unsupported" and "single row" in s.reason]) == len(rows),
                f"{label}: one-row splines reported as skipped")
        return
    theirs, mine = blenders(ob), ours(ob, ex)
    if len(theirs) == 0 and ex.model.patch_count == 0:
        c.check(all(s.kind == "invalid" and s.object_name == ob.name for s in ex.skipped) and ex.skipped,
                f"{label}: Blender draws nothing and we name the invalid splines")
        return
    c.check(theirs.shape == mine.shape, f"{label}: vertex count Blender {theirs.shape} ours {mine.shape}")
    if theirs.shape != mine.shape:
        return
    bbox = np.linalg.norm(theirs.max(axis=0) - theirs.min(axis=0))
    err = np.abs(theirs - mine).max() / bbox
    c.check(err <= 1e-5, f"{label}: max deviation {err:.3g} of the bounding box (limit 1e-5)")
    compared.append((label, ex.model.patch_count, err))


def test_flag_combinations(c):
    # Every primitive under every combination of endpoint/bezier/cyclic in both directions,
    # a sample of the 64 combinations per primitive, random orders and weights.
    combos = list(itertools.product([False, True], repeat=6))
    for kind in PRIMITIVES:
        for flags in rng.sample(combos, 16 if kind in ("curve", "circle") else 20) + [None]:
            ob = add_primitive(kind)
            randomise(ob, flags, rng)
            compare(c, ob, f"{kind} {flags} orders {[ (s.order_u, s.order_v) for s in ob.data.splines]}")
            bpy.data.objects.remove(ob)


def test_transformed_objects(c):
    for kind in PRIMITIVES:
        ob = add_primitive(kind, location=(1.0, -2.0, 0.5))
        ob.rotation_euler = (0.3, -1.1, 2.0)
        ob.scale = (2.0, 0.5, 1.5)
        bpy.context.view_layer.update()
        randomise(ob, None, rng)
        compare(c, ob, f"{kind} rotated and scaled")
        bpy.data.objects.remove(ob)


def test_several_splines(c):
    obs = [add_primitive(k, location=(i * 3.0, 0, 0)) for i, k in enumerate(("surface", "sphere", "torus", "cylinder"))]
    for ob in obs:
        randomise(ob, None, rng)
    for ob in bpy.context.view_layer.objects:
        ob.select_set(ob in obs)
    bpy.context.view_layer.objects.active = obs[0]
    bpy.ops.object.join()
    ob = bpy.context.active_object
    c.check(len(ob.data.splines) >= 4, f"joined object has {len(ob.data.splines)} splines")
    ob.rotation_euler = (0.0, 0.7, 0.2)
    bpy.context.view_layer.update()
    compare(c, ob, "four primitives joined into one object")


c = harness.Checks()
c.run(test_flag_combinations)
c.run(test_transformed_objects)
c.run(test_several_splines)
surfaces = sum(n for _, n, _ in compared)
print(f"compared {len(compared)} objects, {surfaces} surfaces; worst deviation "
      f"{max((e for _, _, e in compared), default=float('nan')):.3g} of the bounding box")
c.check(surfaces >= 50, f"at least 50 surfaces compared, got {surfaces}")
c.finish()
