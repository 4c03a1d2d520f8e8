"""What an atlas is made from: the selected objects (NURBS surfaces, imported CAD models,
meshes and their subdivision limit) as one model in world space, where each patch came
from, and how a patch is named to the user."""

import json

import numpy as np

from ..core import groups, model_store
from ..core.native import native
from . import subd_in
from .extract import Source, extract_surfaces

STORE_KEY = "nurbs_atlas"  # custom property on the atlas object: model + texture NURBS (JSON)
CAD_KEY = "nurbs_atlas_model"  # custom property on an imported CAD object: its exact trimmed NURBS (JSON)
BREP_KEY = "nurbs_atlas_brep"  # custom property on an imported CAD object: its faces as BRep text

MESH_SURFACES = [
    ('AUTO', "Auto", "A mesh with a Subdivision Surface modifier: its limit surface; without: its own faces"),
    ('FACES', "Faces", "The mesh's own faces, as they are (no subdivision)"),
    ('LIMIT', "Limit Surface", "The mesh's Catmull-Clark limit surface, as a Subdivision Surface modifier would make it"),
]


def is_cad_object(ob):
    return ob.type == 'MESH' and CAD_KEY in ob


def is_subd_object(ob):
    """A plain mesh (not an imported CAD model, not an atlas we wrote): its subdivision limit."""
    return ob.type == 'MESH' and CAD_KEY not in ob and STORE_KEY not in ob


def is_source(ob):
    return ob.type == 'SURFACE' or is_cad_object(ob) or is_subd_object(ob)


def is_atlas(ob):
    return ob.type == 'MESH' and STORE_KEY in ob


def atlas_sources(bpy, ob):
    """The objects an atlas was made from that are still in the file, by the names it keeps."""
    try:
        names = {Source.from_list(s).object for s in json.loads(ob[STORE_KEY]).get("sources", [])}
    except (ValueError, TypeError, IndexError):
        return []
    return [o for o in bpy.data.objects if o.name in names and is_source(o)]


def generation_input(bpy, selected):
    """(sources, atlases to replace): the selected sources; or, with no source selected, the
    sources of the selected atlases, each atlas made again from them."""
    sources = [ob for ob in selected if is_source(ob)]
    if sources:
        return sources, []
    atlases = [ob for ob in selected if is_atlas(ob)]
    found = []
    for ob in atlases:
        found.extend(o for o in atlas_sources(bpy, ob) if o not in found)
    return found, (atlases if found else [])


def cad_part(ob):
    """A selected CAD object as a part of core.groups.merge(), in world space."""
    stored = json.loads(ob[CAD_KEY])
    m = np.array(ob.matrix_world, dtype=np.float64)
    for p in stored["patches"]:
        pts = np.asarray(p["points"], dtype=np.float64)
        p["points"] = (pts @ m[:3, :3].T + m[:3, 3]).tolist()
        # A mirroring transform turns the kept side.
        if np.linalg.det(m[:3, :3]) < 0:
            p["reversed"] = not p["reversed"]
    stretch = float(np.linalg.norm(m[:3, :3], axis=0).max())  # edge tolerances: the largest scale
    for pair in stored.get("adjacency", []):
        pair[2:] = [t * stretch for t in pair[2:]]
    return {"kind": "cad", "object": ob.name, "data": stored, "brep": ob.get(BREP_KEY)}


def subd_part(ob, level, surface='AUTO'):
    """A selected mesh as a part: its limit surface (world space), shown at `level`, or at
    its Subdivision Surface modifier's viewport level when `level` is None; or (surface
    'FACES', or 'AUTO' without such a modifier) its own faces, shown as they are."""
    mod = subd_in.subd_modifier(ob)
    faceted = surface == 'FACES' or (surface == 'AUTO' and mod is None)
    data, info = subd_in.subd_part(ob, faceted=faceted)
    own = 0 if faceted else (mod.levels if mod is not None else 2)
    corners = [i for i, k in enumerate(info["corner"]) if k >= 0]  # patches of non-quad faces
    return {"kind": "subd", "object": ob.name, "data": data, "level": own if level is None else level,
            "corners": corners, "fit_error": info["max_fit_error"], "faceted": faceted}


def sources_model(objects, split=False, subd_level=None, mesh_surface='AUTO'):
    """SURFACE objects, imported CAD objects and plain meshes (their subdivision limit
    surface) among `objects` as one model (world transforms applied), with per patch its
    Source and the groups of core.groups. With `split`, closed splines are first cut into
    pieces of at most a quarter turn (closed CAD faces came in cut by the same rule, in the
    shape Open CASCADE meshes)."""
    ex = extract_surfaces(objects)
    if split and ex.model.patch_count and not ex.model.validate():
        model, origin = native().split_closed_patches(ex.model, 4)
        ex.model = model
        ex.sources = [ex.sources[i] for i in origin]
    parts = []
    for ob in objects:
        if is_cad_object(ob):
            parts.append(cad_part(ob))
        elif is_subd_object(ob):
            parts.append(subd_part(ob, subd_level, mesh_surface))
    data, ex.groups = groups.merge(model_store.model_to_data(ex.model), parts)
    for part in parts:  # named by the patch's own name in messages
        ex.sources.extend(Source(part["object"], p["source_id"], part["kind"]) for p in part["data"]["patches"])
    if parts:
        ex.model = model_store.model_from_data(data)
    ex.data = data
    return ex


def source_label(source, name=None):
    """A patch as the user knows it: its object and spline, or (a CAD face, a mesh's patch)
    its own `name`, or its number there."""
    if source.kind == "spline":
        return f"{source.object!r} spline {source.index}"
    return f"{source.object!r} {name or f'patch {source.index}'}"


def patch_label(ex, p):
    """Patch p of extraction `ex` as the user knows it (source_label)."""
    if not 0 <= p < len(ex.sources):
        return f"'?' patch {p}"
    return source_label(ex.sources[p], ex.model.patch_name(p))


def problem_messages(problems, sources):
    """One line per problem: the patch as the user knows it (source_label), then field,
    expected and found."""
    out = []
    for p in problems:
        s = sources[p["patch"]] if 0 <= p["patch"] < len(sources) else Source("?", -1)
        out.append(f"{source_label(s, p.get('patch_name'))}: {p['field']}: expected {p['expected']}, found {p['found']}")
    return out
