"""CAD files into Blender: File › Import › CAD model (NURBS Atlas) on the embedded parts
(built with Open CASCADE), the exact model and shape kept on the object (they survive
save and reopen), Generate Atlas on it with Open CASCADE's watertight mesh,
Retessellate at another deflection keeping the UVs, and broken files (truncated,
random bytes, empty, no faces) that each change nothing."""

import json
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.mesh_out import PARAM_ATTRIBUTE, PATCH_ATTRIBUTE, read_corners  # noqa: E402
from nurbs_atlas.core import model_store  # noqa: E402
from nurbs_atlas.core.native import native  # noqa: E402

nat = native()


def test_import_and_generate(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    path = os.path.join(args.out, "part.brep")
    nat.write_cad_demo_part(path)
    c.check(bpy.ops.import_scene.nurbs_atlas_cad(filepath=path) == {'FINISHED'}, "import finished")
    ob = bpy.data.objects.get("part")
    c.check(ob is not None and ob.type == 'MESH', "a mesh object named after the file")
    if ob is None:
        return
    mesh = ob.data
    c.check(mesh.attributes.get(PATCH_ATTRIBUTE) is not None and mesh.attributes.get(PARAM_ATTRIBUTE) is not None,
            "the nurbs_patch and nurbs_uv attributes")
    data = json.loads(ob["nurbs_atlas_model"])
    faces = {p["source_id"] for p in data["patches"]}
    c.check(len(faces) == 11, f"11 faces kept as patches: {len(faces)}")
    # The through hole, a full cylinder, in quarter turns: one face number, its own (u,v).
    c.check(len(data["patches"]) == 14 and sum(p.get("shape_face", -1) > 0 for p in data["patches"]) == 14,
            f"the hole cut into 4 pieces, each its place in the stored shape: {len(data['patches'])} patches")
    co = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    extent = co.reshape(-1, 3).max(axis=0) - co.reshape(-1, 3).min(axis=0)
    c.check(np.allclose(sorted(extent), [0.02, 0.04, 0.06], rtol=1e-3), f"millimetres to metres: extent {extent}")
    # Save, reopen, generate.
    blend = os.path.join(args.out, "cad.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    bpy.ops.wm.open_mainfile(filepath=blend)
    ob = bpy.data.objects["part"]
    c.check("nurbs_atlas_model" in ob, "the exact model survives save and reopen")
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    c.check(bpy.ops.nurbs_atlas.generate(resolution=6, texture_size=256) == {'FINISHED'}, "generate on the CAD object")
    atlas = bpy.data.objects.get("part Atlas")
    c.check(atlas is not None and atlas.data.uv_layers.active is not None, "an atlas with UVs")
    if atlas is None:
        return
    chk = harness.atlas_uv_check(atlas)
    c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0,
            f"clean UVs: {chk}")
    c.check(chk["seam_pairs"] > 0 and chk["max_seam_gap"] <= 1e-3, f"sewn faces meet in UV: {chk}")
    c.check(_open_edges(atlas.data) == 0, f"Open CASCADE's mesh is watertight: {_open_edges(atlas.data)} open edges")
    c.check(_uv_error(atlas) < 1e-5, f"every UV is its patch's texture NURBS at its (u,v): {_uv_error(atlas)}")
    # Retessellate at a finer deflection: more triangles, the same texture at every (u,v).
    before = len(atlas.data.polygons)
    bpy.ops.object.select_all(action='DESELECT')
    atlas.select_set(True)
    bpy.context.view_layer.objects.active = atlas
    c.check(bpy.ops.nurbs_atlas.retessellate(deflection=2e-4) == {"FINISHED"}, "retessellate at deflection 2e-4")
    after = len(atlas.data.polygons)
    c.check(after > before, f"a finer mesh: {after} > {before} triangles")
    c.check(_open_edges(atlas.data) == 0, "still watertight")
    c.check(_uv_error(atlas) < 1e-5, f"the same UVs at the same (u,v): {_uv_error(atlas)}")
    chk = harness.atlas_uv_check(atlas)
    c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0,
            f"clean UVs after retessellation: {chk}")


def _open_edges(mesh):
    """Edges with one face: 0 for a watertight mesh of a closed solid."""
    vi = np.empty(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", vi)
    tri = vi.reshape(-1, 3)
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return int((counts == 1).sum())


def _uv_error(ob):
    """Largest distance between a corner's UV and its patch's stored texture NURBS at its (u,v)."""
    _, textures, _ = model_store.load(ob["nurbs_atlas"])
    patch, param, uv = read_corners(ob.data)
    want = textures.evaluate(patch.astype(np.int32), param.astype(np.float64))
    return float(np.abs(np.asarray(want) - uv).max())


def test_revolved_part(c):
    """The knob: periodic faces (seam edges), cut-outs; its atlas through Blender."""
    path, ob = _imported(c, "knob.brep", nat.write_cad_revolved_part)
    if ob is None:
        return
    faces = nat.read_cad(path).faces
    read = {p["source_id"] for p in json.loads(ob["nurbs_atlas_model"])["patches"]}
    c.check(len(read) == faces, f"every one of the {faces} faces read (whole or in pieces): {len(read)}")
    atlas = _clean_atlas(c, ob, 256)
    if atlas is not None:
        c.check(_open_edges(atlas.data) == 0, "watertight")


def test_charts_are_uv_islands(c):
    """Each chart of a CAD atlas is one UV island in Blender: the sides of a sewn seam carry one
    UV, so Pack Islands moves every chart whole (it packed pieces of charts apart where the
    sides differed by the CAD mesh's parameter tolerance)."""
    _, ob = _imported(c, "knob.brep", nat.write_cad_revolved_part)
    if ob is None:
        return
    atlas = _clean_atlas(c, ob, 256)
    if atlas is None:
        return
    me = atlas.data
    chart = np.empty(len(me.polygons), dtype=np.int32)
    me.attributes["nurbs_chart"].data.foreach_get("value", chart)
    charts = len(np.unique(chart))
    islands = harness.uv_islands(me)
    c.check(islands == charts, f"one UV island per chart: {islands} islands, {charts} charts")
    for o in bpy.context.view_layer.objects:
        o.select_set(o == atlas)
    bpy.context.view_layer.objects.active = atlas
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.context.scene.tool_settings.use_uv_select_sync = True
    c.check(bpy.ops.uv.pack_islands(rotate=True, margin=0.002) == {'FINISHED'}, "Pack Islands ran")
    bpy.ops.object.mode_set(mode='OBJECT')
    pieces = harness.uv_islands(atlas.data)
    c.check(pieces == charts, f"Pack Islands moved every chart whole: {pieces} pieces, {charts} charts")


def _imported(c, name, write):
    """An embedded model written by `write` as `name` and imported into an empty scene:
    (path, the imported object or None)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    path = os.path.join(args.out, name)
    write(path)
    c.check(bpy.ops.import_scene.nurbs_atlas_cad(filepath=path) == {'FINISHED'}, f"{name} imported")
    ob = bpy.data.objects.get(os.path.splitext(name)[0])
    c.check(ob is not None, f"an object named after {name}")
    return path, ob


def _clean_atlas(c, ob, size):
    """Generate Atlas on `ob` alone; checks that its UVs are clean (no overlap, nothing
    flipped, sewn faces meeting) and returns the atlas object (None when none was made)."""
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    c.check(bpy.ops.nurbs_atlas.generate(texture_size=size) == {'FINISHED'}, f"generate on {ob.name}")
    atlas = bpy.data.objects.get(f"{ob.name} Atlas")
    if atlas is None:
        c.check(False, f"an atlas of {ob.name}")
        return None
    chk = harness.atlas_uv_check(atlas)
    c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0
            and chk["max_seam_gap"] <= 1e-3, f"{ob.name}: clean UVs: {chk}")
    return atlas


def test_closed_faces(c):
    """A full sphere, torus, cone and cut cylinder from a STEP file: the closed faces come in
    cut into quarter turns (one face number, the face's own (u,v)), outward and consistently
    wound; the atlas in Blender is clean, also next to the poles (a sphere's, the cone's apex)."""
    _, ob = _imported(c, "closed.step", nat.write_cad_closed_faces)
    if ob is None:
        return
    patches = json.loads(ob["nurbs_atlas_model"])["patches"]
    pieces = {}
    for p in patches:
        pieces[p["source_id"]] = pieces.get(p["source_id"], 0) + 1
    c.check((pieces.get(1), pieces.get(2), pieces.get(3), pieces.get(5)) == (8, 16, 4, 4),
            f"sphere 8 pieces, torus 16, cone 4, cut cylinder 4: {pieces}")
    c.check(harness.miswound_edges(ob.data) == 0, f"consistently wound: {harness.miswound_edges(ob.data)} edges")
    c.check(harness.signed_volume(ob.data) > 0, f"outward: volume {harness.signed_volume(ob.data)}")
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    c.check(bpy.ops.nurbs_atlas.generate(texture_size=512) == {'FINISHED'}, "generate on the closed faces")
    atlas = bpy.data.objects.get("closed Atlas")
    if atlas is None:
        c.check(False, "an atlas of the closed faces")
        return
    chk = harness.atlas_uv_check(atlas)
    # Open CASCADE meshes the cone with slivers along generators from the apex (three corners
    # on one line in 3D, not in (u,v)): refined away, they leave nothing flipped or overlapping.
    c.check(chk["overlaps_within_charts"] == 0 and chk["overlaps_between_charts"] == 0 and chk["flipped"] == 0
            and chk["zero_area"] == 0 and chk["max_seam_gap"] <= 1e-3, f"clean UVs, also at the apex: {chk}")
    c.check(_uv_error(atlas) < 1e-5, f"every UV is its patch's texture NURBS at its (u,v): {_uv_error(atlas)}")


def _refused(c, path, what):
    """Import of a broken file: CANCELLED with a report naming it, nothing added."""
    bpy.ops.wm.read_homefile(use_empty=True)
    before = len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials)
    try:
        result = bpy.ops.import_scene.nurbs_atlas_cad(filepath=path)
    except RuntimeError as exc:  # Blender raises the operator's error report in background mode
        result = str(exc)
    c.check(result == {'CANCELLED'} or os.path.basename(path) in str(result), f"{what}: refused naming the file: {result}")
    c.check((len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials)) == before, f"{what}: nothing added")


def test_bad_files(c):
    step = os.path.join(args.out, "part.step")
    nat.write_cad_demo_part(step)
    with open(step, "rb") as f:
        text = f.read()
    cases = {
        "truncated.step": text[:len(text) // 2],
        "noise.step": np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8).tobytes(),
        "empty.step": b"",
        "nofaces.step": b"ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION((''),'2;1');\n"
                        b"FILE_NAME('x','2026-01-01',(''),(''),'','','');\n"
                        b"FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));\nENDSEC;\nDATA;\n"
                        b"#1=CARTESIAN_POINT('',(0.,0.,0.));\nENDSEC;\nEND-ISO-10303-21;\n",
        "not_a_step.step": b"not a step file\n",
    }
    for name, data in cases.items():
        path = os.path.join(args.out, name)
        with open(path, "wb") as f:
            f.write(data)
        _refused(c, path, name)
    _refused(c, os.path.join(args.out, "missing.iges"), "a missing file")


def test_threshold_preference_decides(c):
    """The panel's button (the operator with no options given) makes the atlas the threshold
    preference asks for: the knob in fewer charts at a large threshold than at a small one,
    each clean."""
    prefs = bpy.context.preferences.addons["nurbs_atlas"].preferences
    charts = {}
    try:
        for t in (0.02, 0.5):
            _, ob = _imported(c, "knob.brep", nat.write_cad_revolved_part)
            if ob is None:
                return
            prefs.threshold = t
            atlas = _clean_atlas(c, ob, 512)
            if atlas is None:
                return
            data = json.loads(atlas["nurbs_atlas"])
            c.check(abs(data["options"]["threshold"] - t) < 1e-6, f"the atlas was made at {t}: {data['options']}")
            charts[t] = len(data["charts"])
            # The panel shows the share of the surface within that tolerance.
            s = bpy.context.scene.nurbs_atlas
            c.check(abs(s.last_threshold - t) < 1e-6 and 0.5 < s.last_within_area <= 1.0
                    and 0.5 < s.last_within_angle <= 1.0,
                    f"within {t}: area {s.last_within_area}, angles {s.last_within_angle}")
    finally:
        prefs.threshold = 0.1
    c.check(charts[0.5] < charts[0.02], f"fewer charts at the larger threshold: {charts}")


c = harness.Checks()
for t in (test_import_and_generate, test_revolved_part, test_charts_are_uv_islands, test_closed_faces,
          test_threshold_preference_decides, test_bad_files):
    c.run(t)
c.finish()
