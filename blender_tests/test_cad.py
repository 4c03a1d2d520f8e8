"""CAD files into Blender: File › Import › CAD model (NURBS Atlas) on the embedded part
(built with Open CASCADE), the exact model kept on the object (it survives save and
reopen), Generate Atlas on it, and an unreadable file that changes nothing."""

import json
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.mesh_out import PARAM_ATTRIBUTE, PATCH_ATTRIBUTE  # noqa: E402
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
    c.check(len(data["patches"]) == 11, f"11 faces kept as patches: {len(data['patches'])}")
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


def test_unreadable_file(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    path = os.path.join(args.out, "broken.step")
    with open(path, "w") as f:
        f.write("not a step file\n")
    before = len(bpy.data.objects), len(bpy.data.meshes)
    try:
        result = bpy.ops.import_scene.nurbs_atlas_cad(filepath=path)
    except RuntimeError as exc:
        result = str(exc)
    c.check(result == {'CANCELLED'} or "broken.step" in str(result), f"refused naming the file: {result}")
    c.check((len(bpy.data.objects), len(bpy.data.meshes)) == before, "nothing added")


c = harness.Checks()
for t in (test_import_and_generate, test_unreadable_file):
    c.run(t)
c.finish()
