"""The add-on as a user installs it: the zip (scripts/package.sh) through Preferences › Add-ons
› Install in Blender 3.4, as an extension from a file in 4.2+; then an atlas on a NURBS torus
from the operator, a UV layer, image and material ready to paint, and a sewing pattern.

Run as Blender's script (blender -b --factory-startup --python test_install.py -- --zip Z --out D)
or with pip's bpy module (python test_install.py -- --zip Z --out D), with BLENDER_USER_*
pointing at a scratch folder so that nothing is installed for the real user."""

import argparse
import os
import sys

import bpy
import addon_utils  # after bpy: with pip's bpy module, importing bpy puts it on the path

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import harness  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--zip", required=True)
ap.add_argument("--out", required=True)
args = ap.parse_args(argv)
os.makedirs(args.out, exist_ok=True)


def install(c):
    """Installs and enables the zip as the Preferences would; returns the add-on's module name."""
    bpy.ops.wm.read_homefile(use_empty=True)
    if bpy.app.version >= (4, 2, 0):
        result = bpy.ops.extensions.package_install_files(filepath=args.zip, repo="user_default",
                                                          enable_on_install=True)
        name = "bl_ext.user_default.nurbs_atlas"
    else:
        result = bpy.ops.preferences.addon_install(filepath=args.zip, overwrite=True)
        name = "nurbs_atlas"
        addon_utils.enable(name, default_set=True)
    c.check(result == {'FINISHED'}, f"Blender {bpy.app.version_string} installs the zip: {result}")
    c.check(name in bpy.context.preferences.addons, f"{name} enabled: {sorted(bpy.context.preferences.addons.keys())}")
    module = sys.modules.get(name)
    where = os.path.dirname(module.__file__) if module else ""
    source = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "addon", "nurbs_atlas"))
    c.check(where and os.path.abspath(where) != source, f"the installed copy runs, not the source tree: {where}")
    c.check(os.access(os.path.join(where, "nurbs-atlas"), os.F_OK), "the CAD reader is inside the installed add-on")
    prefs = bpy.context.preferences.addons[name].preferences
    c.check(prefs is not None and hasattr(prefs, "threshold"), "the add-on's preferences are reachable by its package name")
    return name


def generate_and_paint(c):
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.surface.primitive_nurbs_surface_torus_add()
    torus = bpy.context.active_object
    result = bpy.ops.nurbs_atlas.generate(resolution=4, texture_size=256)
    c.check(result == {'FINISHED'}, f"generate on a NURBS torus: {result}")
    atlas = bpy.context.view_layer.objects.active
    c.check(atlas is not torus and atlas.type == 'MESH', "an atlas object")
    c.check(atlas.data.uv_layers.active is not None and atlas.data.uv_layers.active.name == "NURBS Atlas",
            "the NURBS Atlas UV layer is active")
    mat = atlas.data.materials[0] if atlas.data.materials else None
    images = [n.image for n in mat.node_tree.nodes if n.type == "TEX_IMAGE"] if mat and mat.node_tree else []
    c.check(len(images) == 1 and images[0].size[0] == 256, "a material with a 256² image to paint")
    chk = harness.atlas_uv_check(atlas) if "nurbs_atlas" in sys.modules else None
    if chk is not None:
        c.check(chk["flipped"] == 0 and chk["overlaps_between_charts"] == 0, f"a clean atlas: {chk}")
    svg = os.path.join(args.out, "torus_pattern.svg")
    result = bpy.ops.nurbs_atlas.export_pattern(filepath=svg, file_format='BOTH')
    c.check(result == {'FINISHED'} and os.path.exists(svg) and os.path.exists(svg[:-4] + ".dxf"),
            f"the sewing pattern as SVG and DXF: {result}")


c = harness.Checks()
name = None
try:
    name = install(c)
except Exception as exc:  # reported as a failed check, with the reason
    c.check(False, f"install: {exc!r}")
if name:
    c.run(generate_and_paint)
c.finish()
