"""The benchmark's models: the embedded ones (always), the Newell teaset and every CAD
file of a models folder (when present), each loaded as the CLI and the add-on load it,
with the mesh its atlas is measured on (patch and (u,v) per vertex)."""

import os

import numpy as np

CAD_EXTENSIONS = (".step", ".stp", ".iges", ".igs", ".brep")
TEASET = ("teapot.bpt", "teacup.bpt", "teaspoon.bpt")
CAD_DEFLECTION = 1e-3     # relative, as the CLI's atlas command
SAMPLES_PER_SPAN = 8      # NURBS tessellation, as the CLI's atlas command
SUBD_LEVEL = 3


class Entry:
    """A model of the benchmark: `load()` gives (native Model, mesh dict) where the mesh
    has positions, parameters, triangles, triangle_patch, vertex_patch (numpy)."""

    def __init__(self, name, kind, load, source, path=None):
        self.name, self.kind, self.load, self.source, self.path = name, kind, load, source, path


def _split(nat, model):
    return nat.split_closed_patches(model, 4)[0]


def _grid_mesh(nat, model):
    return {k: np.asarray(v) for k, v in nat.tessellate(model, SAMPLES_PER_SPAN).items()}


def _nurbs(nat, make):
    def load():
        model = _split(nat, make())
        return model, _grid_mesh(nat, model)
    return load


def _cad(nat, path):
    def load():
        cad = nat.read_cad(path)
        mesh = {k: np.asarray(v) for k, v in cad.tessellate(CAD_DEFLECTION).items()}
        return cad.model, mesh
    return load


def _suzanne(nat):
    def load():
        import bpy

        from nurbs_atlas.blender_io import subd_in

        bpy.ops.mesh.primitive_monkey_add()
        ob = bpy.context.active_object
        arrays = subd_in.mesh_arrays(ob)
        bpy.data.objects.remove(ob)
        model, info = nat.subdivision_model(arrays["vertices"], arrays["face_sizes"], arrays["face_vertices"],
                                            arrays.get("crease_edges"), arrays.get("crease_sharpness"))
        segments = np.full(model.patch_count, 2 ** SUBD_LEVEL, dtype=np.int32)
        segments[np.asarray(info["corner"]) >= 0] = 2 ** (SUBD_LEVEL - 1)
        return model, {k: np.asarray(v) for k, v in nat.tessellate_uniform(model, segments).items()}
    return load


def entries(nat, models_dir, work_dir, quick=False):
    """The embedded models first, then the teaset, then the CAD files by name."""
    part = os.path.join(work_dir, "part.brep")
    knob = os.path.join(work_dir, "knob.brep")
    nat.write_cad_demo_part(part)
    nat.write_cad_revolved_part(knob)
    out = [
        Entry("demo", "nurbs", _nurbs(nat, nat.demo_model), "embedded"),
        Entry("part", "cad", _cad(nat, part), "embedded (Open CASCADE)", part),
        Entry("knob", "cad", _cad(nat, knob), "embedded (Open CASCADE)", knob),
    ]
    if quick:
        return out
    out.append(Entry("suzanne", "subd", _suzanne(nat), "Blender's monkey, Catmull-Clark limit"))
    if models_dir and os.path.isdir(models_dir):
        tea = [os.path.join(models_dir, f) for f in TEASET if os.path.exists(os.path.join(models_dir, f))]
        for path in tea:
            out.append(Entry(os.path.splitext(os.path.basename(path))[0], "nurbs",
                             _nurbs(nat, lambda p=path: nat.read_bpt(p)), "Newell teaset"))
        if len(tea) == len(TEASET):
            def teaset():
                # The three side by side along x (as bench-charts places copies), one model.
                model, x = nat.Model(), 0.0
                for path in tea:
                    part_model = nat.read_bpt(path)
                    surfaces = [part_model.surface(i) for i in range(part_model.patch_count)]
                    lo = min(float(np.asarray(s.points)[..., 0].min()) for s in surfaces)
                    hi = max(float(np.asarray(s.points)[..., 0].max()) for s in surfaces)
                    for i, s in enumerate(surfaces):
                        pts = np.array(s.points, dtype=np.float64)
                        pts[..., 0] += x - lo
                        moved = nat.Surface(s.order_u, s.order_v, np.asarray(s.knots_u), np.asarray(s.knots_v), pts,
                                            None if s.weights is None else np.asarray(s.weights))
                        model.add_patch(moved, name=os.path.basename(path) + " " + part_model.patch_name(i),
                                        source_id=model.patch_count)
                    x += (hi - lo) * 1.2
                return model
            out.append(Entry("teaset", "nurbs", _nurbs(nat, teaset), "teapot + teacup + teaspoon"))
        for f in sorted(os.listdir(models_dir), key=str.lower):
            if f.lower().endswith(CAD_EXTENSIONS):
                path = os.path.join(models_dir, f)
                out.append(Entry(os.path.splitext(f)[0], "cad", _cad(nat, path), f, path))
    return out
