"""Every CAD model in ../shared/data/models through Blender, as a user would: File ›
Import › CAD model, then Generate Atlas. Fails where ../shared is absent (CI always has
it); the embedded parts of test_cad.py cover the same paths without it.

Per model it checks that the face count is Open CASCADE's (faces read, whole or in the
pieces of a closed face, + skipped faces),
that an atlas is written, that every chart is a union of whole faces and one UV island as
Blender joins them, and — on the UV triangles Blender holds, checked independently — overlaps
within and between charts, flipped triangles and the UV gap where two sewn faces meet (at most
1e-3 of the atlas).
Models with a known shortfall are reported with their figures and must not get worse;
the others must be clean. A table of the figures is printed and written as JSON."""

import json
import os
import sys
import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

args = harness.setup()
from nurbs_atlas.blender_io.mesh_out import read_corners  # noqa: E402
from nurbs_atlas.core import model_store  # noqa: E402
from nurbs_atlas.core.native import native  # noqa: E402

nat = native()
MODELS = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data", "models"))

# Known shortfalls with the add-on's defaults (weak strictness along +Z): overlapping
# triangle pairs within charts, flipped triangles and faces skipped, per model. These may
# not get worse; a model not listed must be clean. Every face of every shared model reads,
# and every shared model is clean.
KNOWN = {}
# Edges of the imported mesh that two triangles run the same way (faces wound against each
# other) with every face wound by its B-rep orientation: these files keep some, which may not
# grow; every other model must have none. trj3's are where two bodies touch (foot_front's faces
# on foot_back's, main_body_back's faces 7 and 8 on main_body_front's 40 and 39), each wound as
# its own body's outside, welded into one mesh; its closed faces cut into quarter turns put more
# mesh edges along the contact.
KNOWN_MISWOUND_EDGES = {"nist_ctc_02_asme1_ap242-e2.stp": 64, "trj3_s1-id-203.stp": 168}
# UV islands beyond one per chart (Blender's Pack Islands moves each island on its own): where
# two parts of a chart meet only at a point, or along a seam whose two sides' UVs lie further
# apart than the sewn tolerance. These may not grow; T-junctions along sewn seams are split, so
# every other model has one island per chart.
KNOWN_EXTRA_ISLANDS = {"Ventilator.stp": 1, "nist_ctc_02_asme1_ap242-e2.stp": 2}


def run_model(c, name, table):
    path = os.path.join(MODELS, name)
    bpy.ops.wm.read_homefile(use_empty=True)
    cad = nat.read_cad(path)
    t0 = time.perf_counter()
    c.check(bpy.ops.import_scene.nurbs_atlas_cad(filepath=path) == {'FINISHED'}, f"{name}: imported")
    t_import = time.perf_counter() - t0
    ob = next((o for o in bpy.data.objects if o.type == 'MESH'), None)
    if ob is None:
        c.check(False, f"{name}: an imported object")
        return
    stored = json.loads(ob["nurbs_atlas_model"])["patches"]
    patches, read = len(stored), len({p["source_id"] for p in stored})
    miswound = harness.miswound_edges(ob.data)
    c.check(miswound <= KNOWN_MISWOUND_EDGES.get(name, 0),
            f"{name}: imported mesh consistently wound: {miswound} edges run twice the same way")
    c.check(read + len(cad.skipped) == cad.faces,
            f"{name}: {read} faces read + {len(cad.skipped)} skipped = {cad.faces} faces")
    ob.select_set(True)
    bpy.context.view_layer.objects.active = ob
    t0 = time.perf_counter()
    c.check(bpy.ops.nurbs_atlas.generate(texture_size=1024) == {'FINISHED'}, f"{name}: atlas generated")
    t_generate = time.perf_counter() - t0
    atlas = bpy.data.objects.get(ob.name + " Atlas")
    if atlas is None:
        c.check(False, f"{name}: an atlas object")
        return
    data = json.loads(atlas["nurbs_atlas"])
    chart = model_store.patch_charts(data)
    # Whole faces: every face's triangles carry its patch, every patch is in one chart.
    patch_of, _, _ = read_corners(atlas.data)
    c.check(sorted(p for m in data["charts"] for p in m) == list(range(patches)),
            f"{name}: every patch in exactly one chart")
    c.check(set(np.unique(patch_of).tolist()) <= set(range(patches)), f"{name}: triangles name their patch")
    chk = harness.atlas_uv_check(atlas)
    islands = harness.uv_islands(atlas.data)
    fig = data["figures"]
    row = {"model": name, "faces": cad.faces, "trimmed": cad.trimmed_faces, "skipped": len(cad.skipped),
           "charts": fig["charts"], "l2": round(fig["l2_stretch"], 4), "linf": round(fig["linf_stretch"], 2),
           "packing": round(fig["packing_efficiency"], 3), "overlaps_within": chk["overlaps_within_charts"],
           "overlaps_between": chk["overlaps_between_charts"], "flipped": chk["flipped"], "zero_uv_area": chk["zero_area"],
           "seam_gap": chk["max_seam_gap"], "import_s": round(t_import, 2), "generate_s": round(t_generate, 2),
           "triangles": chk["triangles"], "uv_islands": islands}
    table.append(row)
    c.check(islands - fig["charts"] <= KNOWN_EXTRA_ISLANDS.get(name, 0),
            f"{name}: one UV island per chart: {islands} islands, {fig['charts']} charts")
    known = KNOWN.get(name)
    c.check(chk["overlaps_between_charts"] == 0, f"{name}: no overlap between charts: {row}")
    c.check(chk["max_seam_gap"] <= 1e-3, f"{name}: sewn faces meet in UV: {row}")
    if known is None:
        c.check(chk["overlaps_within_charts"] == 0 and chk["flipped"] == 0 and not cad.skipped,
                f"{name}: clean: {row}")
    else:
        print(f"KNOWN SHORTFALL {name}: {chk['overlaps_within_charts']} overlapping triangle pairs within charts, "
              f"{chk['flipped']} flipped, {len(cad.skipped)} faces skipped")
        c.check(chk["overlaps_within_charts"] <= known["overlaps"] and chk["flipped"] <= known["flipped"]
                and len(cad.skipped) <= known["skipped"], f"{name}: no worse than known ({known}): {row}")


c = harness.Checks()
table = []
names = sorted(n for n in os.listdir(MODELS) if os.path.splitext(n)[1].lower() in (".stp", ".step", ".igs", ".iges")) \
    if os.path.isdir(MODELS) else []
c.check(bool(names), f"the shared CAD models in {MODELS} (CI always has ../shared)")
for name in names:
    c.run(run_model, name, table)
for row in table:
    print(json.dumps(row))
with open(os.path.join(args.out, "cad_models.json"), "w") as f:
    json.dump(table, f, indent=1)
c.finish()
