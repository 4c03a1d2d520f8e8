"""The operators: Check, Generate Atlas, Retessellate, Export Sewing Pattern and the CAD
import. What they read and write in Blender lives in blender_io/, what needs no Blender in
core/; the operators run them and report."""

import json
import os
import threading

import bpy
import numpy as np

from . import preferences
from .blender_io import subd_in, units
from .blender_io.extract import extract_surfaces
from .blender_io.material import face_colour_materials, make_image, make_material
from .blender_io.mesh_out import CHART_ATTRIBUTE, UV_LAYER, build_mesh, join_sewn_corners, wound_triangles
from .blender_io.sources import (BREP_KEY, CAD_KEY, MESH_SURFACES, STORE_KEY, generation_input, is_atlas, is_source,
                                 patch_label, problem_messages, sources_model)
from .core import cad_process, figures, groups, model_store
from .core.options import RANGES, stored_texture_size
from .core.native import NativeUnavailable, native
from .properties import ATLAS_OPTIONS, AtlasOptions, TessellationOptions, option_property, scene_option, scene_settings


class NURBS_ATLAS_OT_check(bpy.types.Operator):
    """Read the selected NURBS surfaces into a model and report every problem found"""

    bl_idname = "nurbs_atlas.check"
    bl_label = "Check NURBS"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        if any(ob.type == 'SURFACE' for ob in context.selected_objects):
            return True
        _why_not(cls, "Select NURBS surface objects")
        return False

    def execute(self, context):
        settings = context.scene.nurbs_atlas
        try:
            ex = extract_surfaces(context.selected_objects)
        except NativeUnavailable as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        for s in ex.skipped:
            self.report({'WARNING'}, s.message())
        problems = ex.model.validate()
        for msg in problem_messages(problems, ex.sources):
            self.report({'WARNING'}, msg)
        settings.last_patches = ex.model.patch_count
        settings.last_skipped = len(ex.skipped)
        settings.last_message = (f"{ex.model.patch_count} patches, {len(ex.skipped)} splines skipped, "
                                 f"{len(problems)} problems")
        self.report({'INFO'}, settings.last_message)
        return {'FINISHED'}


def _remove_blocks(made):
    """Removes the datablocks a failed operator created, newest first: (collection name, block)."""
    for kind, block in reversed(made):
        getattr(bpy.data, kind).remove(block)


# Jobs running in the background, for the sidebar: name -> (stage, percent). Kept here, not
# in the scene, so that nothing of it is saved with the file.
RUNNING = {}


def _redraw_panels(context):
    screen = context.window.screen if context.window else None
    for area in screen.areas if screen else ():
        if area.type in {'VIEW_3D', 'IMAGE_EDITOR'}:
            area.tag_redraw()


def _why_not(cls, message):
    """The reason a disabled button shows in its tooltip (Blender 3.0+)."""
    if hasattr(cls, "poll_message_set"):
        cls.poll_message_set(message)


def _active_atlas(cls, context):
    ob = context.active_object
    if ob is not None and is_atlas(ob):
        return True
    _why_not(cls, "Make an atlas (Generate Atlas) the active object")
    return False


def _select_only(context, ob):
    for other in context.selected_objects:
        other.select_set(False)
    ob.select_set(True)
    context.view_layer.objects.active = ob


def _start_in_background(op, context, key, work):
    """Runs `work()` in a worker thread for a modal operator `op`: its result lands in
    op._result[key] (an exception in op._result["error"], reported on the main thread), a
    timer wakes op.modal() every 0.1 s, and the progress indicator is started."""
    op._result = {}

    def run():
        try:
            op._result[key] = work()
        except BaseException as exc:
            op._result["error"] = exc

    op._thread = threading.Thread(target=run, daemon=True)
    op._thread.start()
    wm = context.window_manager
    op._timer = wm.event_timer_add(0.1, window=context.window)
    wm.progress_begin(0, 100)
    wm.modal_handler_add(op)


class _BackgroundJob:
    """A modal operator whose work runs in a worker thread (_start_in_background). Stopped,
    by Esc or by Blender (cancel), it waits for the worker, ends the job and makes nothing."""

    def _stop_work(self):
        raise NotImplementedError

    def _end(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def _stop(self, context):
        self._stop_work()
        self._thread.join()
        self._end(context)

    def cancel(self, context):
        """Blender ends the job from outside (a file opened, the window closed): the work
        stops too and nothing is made."""
        self._stop(context)


def _atlas_mesh(name, model_data, grps, textures, patch_chart, resolution, deflection):
    """A new atlas Mesh: each group tessellated its way (core.groups), CAD meshes refined where
    their triangles would not carry the texture (TextureSet.refine), every vertex's UV
    its patch's texture NURBS at its (u,v), triangles wound counter-clockwise in UV, each
    face's chart (the sewing pattern's piece) in "nurbs_chart"."""
    t = groups.tessellate(model_data, grps, resolution, deflection, cad_timeout=preferences.cad_time_limit())
    # Open CASCADE's slivers along curved borders, whose triangles would not carry the
    # texture, flipped or split; grids (splines, subdivision levels) stay as they are.
    cad_patches = [i for g in grps if g["kind"] == "cad" for i in g["patches"]]
    if cad_patches:
        t = textures.refine(t, model_store.model_from_data(model_data), patches=cad_patches)
    tris = wound_triangles(t["triangles"], t["triangle_patch"], textures.orientation())
    uvs = textures.evaluate(t["vertex_patch"].astype(np.int32), t["parameters"])
    return build_mesh(bpy, name, t["positions"], t["parameters"], uvs, tris, t["triangle_patch"],
                      patch_chart=patch_chart,
                      stitch_patches=[i for g in grps if g["kind"] != "subd" for i in g["patches"]])


class NURBS_ATLAS_OT_generate(_BackgroundJob, AtlasOptions, bpy.types.Operator):
    """Build a texture atlas of the selected NURBS surfaces, imported CAD models and meshes (their subdivision limit surface): a mesh with "NURBS Atlas" UVs, an image and a material ready for Texture Paint"""

    bl_idname = "nurbs_atlas.generate"
    bl_label = "Generate Atlas"
    bl_options = {'REGISTER', 'UNDO'}

    mesh_surface: bpy.props.EnumProperty(
        name="Mesh Surface", items=MESH_SURFACES, default='AUTO',
        description="What a mesh's atlas covers: its own faces, or its subdivision limit surface")
    in_place: bpy.props.BoolProperty(
        name="Unwrap in Place", default=True,
        description="Meshes shown without subdivision (level 0) get the NURBS Atlas UV layer on themselves, as an "
                    "unwrap does, instead of a new atlas object")
    hide_sources: bpy.props.BoolProperty(
        name="Hide Sources", default=True,
        description="Hide the objects the atlas is made from (they stay in the file), so that the atlas, which "
                    "lies exactly on them, shows alone instead of flickering with them")
    texture_size: bpy.props.IntProperty(
        name="Texture Size", min=RANGES["texture_size"][0], max=RANGES["texture_size"][1], default=2048,
        options={'HIDDEN', 'SKIP_SAVE'},
        description="A square image of this many pixels, for scripts: texture_width and texture_height at once "
                    "(either given itself wins)")

    @classmethod
    def poll(cls, context):
        if "atlas" in RUNNING:
            _why_not(cls, "An atlas is being made (Esc cancels it)")
            return False
        # A selected atlas passes too: Generate on it makes it again from its sources, and
        # the redo panel (which polls with the new atlas selected) stays open.
        if any(is_source(ob) or is_atlas(ob) for ob in context.selected_objects):
            return True
        _why_not(cls, "Select NURBS surfaces, an imported CAD model, a mesh or an atlas")
        return False

    # -- options ---------------------------------------------------------------------------------
    def _take_defaults(self, context):
        """Every option by the one rule (core.options.option_value): the caller's argument,
        else the scene's own value (the sidebar), else the add-on preference."""
        prefs = preferences.get(context)
        scene = scene_settings(context.scene, prefs)
        # texture_size: a square image of that many pixels, where a side is not given itself.
        square = self.texture_size if self.properties.is_property_set("texture_size") else None
        for name in ATLAS_OPTIONS:
            given = getattr(self, name) if self.properties.is_property_set(name) else None
            if given is None and name in ("texture_width", "texture_height"):
                given = square
            setattr(self, name, scene_option(scene, prefs, name, given))

    def _options(self):
        return dict(strictness=self.strictness, direction=tuple(self.direction), threshold=self.threshold,
                    grid_cells=self.grid_cells, texture_width=self.texture_width, texture_height=self.texture_height,
                    margin=self.margin, tiles=self.tiles)

    # -- stages ------------------------------------------------------------------------------------
    def _prepare(self, context):
        """The model of the selected surfaces, or None after reporting why not."""
        sources, self._replaces = generation_input(bpy, context.selected_objects)
        self._replaces = [ob.name for ob in self._replaces]
        if not sources:
            self.report({'ERROR'}, "none of the selected atlases' source objects is in the file any more")
            return None
        for ob in sources:  # a mesh in Edit Mode: its edits, not the mesh as it was on entering
            if ob.mode == 'EDIT':
                ob.update_from_editmode()
        ex = sources_model(sources, split=True, subd_level=self.subd_level if self.subd_level >= 0 else None,
                            mesh_surface=self.mesh_surface)
        ex.objects = sources
        ex.model.metres_per_unit = units.metres_per_unit(context.scene)  # for the true-size pattern
        ex.data["metres_per_unit"] = ex.model.metres_per_unit
        for s in ex.skipped:
            self.report({'WARNING'}, s.message())
        if ex.model.patch_count == 0:
            self.report({'ERROR'}, "no usable NURBS surface among the selected objects"
                                   + (f" ({len(ex.skipped)} splines skipped)" if ex.skipped else ""))
            return None
        problems = ex.model.validate()
        if problems:
            for msg in problem_messages(problems, ex.sources):
                self.report({'ERROR'}, msg)
            return None
        return ex

    def _in_place_targets(self, ex, atlas, textures):
        """[(mesh object, per-corner loops, per-corner UV, per-polygon chart)] when the atlas can
        go onto its source meshes themselves: only meshes, each shown at level 0, and no
        polygon whose corner patches lie in different charts; else None."""
        if (not self.in_place or self._replaces or not ex.groups
                or any(g["kind"] != "subd" or int(g["level"]) != 0 for g in ex.groups)):
            return None  # (an atlas object being made again stays an atlas object)
        chart = np.asarray(atlas.patch_chart)
        targets = []
        for g in ex.groups:
            ob = bpy.data.objects.get(g["object"])
            if ob is None:
                return None
            arrays = subd_in.mesh_arrays(ob)
            patch, uv = subd_in.corner_patches(arrays, g["patches"])
            sizes = arrays["face_sizes"].astype(np.int64)
            starts = np.cumsum(sizes) - sizes
            corner_chart = chart[patch]
            if np.any(np.minimum.reduceat(corner_chart, starts) != np.maximum.reduceat(corner_chart, starts)):
                self.report({'INFO'}, f"{ob.name!r}: a polygon's corners lie in different charts: a new atlas object")
                return None
            face_chart = np.empty(len(sizes), dtype=np.int32)
            face_chart[arrays["face_order"]] = corner_chart[starts]
            corner_uv = join_sewn_corners(arrays["face_vertices"], corner_chart,
                                          textures.evaluate(patch.astype(np.int32), uv), sizes)
            targets.append((ob, arrays["face_loops"], corner_uv, face_chart))
        return targets

    def _write_in_place(self, targets):
        """The UV layer (and the chart of each face) onto the source meshes; an image to paint, and
        a material where the mesh has none. Returns the first mesh object. The images are made
        first: where one cannot be made, nothing of the meshes has changed."""
        images = []
        try:
            for ob, _, _, _ in targets:
                images.append(make_image(bpy, f"{ob.name} Atlas", self.texture_width, self.texture_height, self.tiles))
        except Exception:
            _remove_blocks([("images", image) for image in images])
            raise
        for (ob, loops, uv, face_chart), image in zip(targets, images):
            me = ob.data
            values = np.zeros((len(me.loops), 2), dtype=np.float32)
            values[loops] = uv
            layer = me.uv_layers.get(UV_LAYER) or me.uv_layers.new(name=UV_LAYER)
            layer.data.foreach_set("uv", values.ravel())
            me.uv_layers.active = layer
            attr = me.attributes.get(CHART_ATTRIBUTE)
            if attr is not None:
                me.attributes.remove(attr)
            me.attributes.new(CHART_ATTRIBUTE, 'INT', 'FACE').data.foreach_set("value", face_chart)
            if len(me.materials) == 0:
                me.materials.append(make_material(bpy, f"{ob.name} Atlas", image))
            else:
                self.report({'INFO'}, f"{ob.name!r}: its materials are kept; the image {image.name!r} is ready to "
                                      "paint (use it in an Image Texture with the NURBS Atlas UV map)")
            me.update()
        return targets[0][0]

    def _finish(self, context, ex, atlas):
        """Creates the atlas object, its image and material (or, in place, the UV layer on the
        source meshes); removes what it made on failure."""
        made = []
        targets = self._in_place_targets(ex, atlas, atlas.texture_set())
        if targets is not None:
            ob = self._write_in_place(targets)
            summary = atlas.summary
            name = ob.name
            if context.mode != 'OBJECT':
                bpy.ops.object.mode_set(mode='OBJECT')
            _select_only(context, ob)
            return self._report_figures(context, ex, atlas, summary, name, ob)
        try:
            nat = native()
            active = context.view_layer.objects.active
            base = (active.name if active is not None and active in ex.objects
                    else ex.objects[0].name)
            name = f"{base} Atlas"
            textures = atlas.texture_set()
            mesh = _atlas_mesh(name, ex.data, ex.groups, textures, atlas.patch_chart, self.resolution,
                               self.deflection)
            made.append(("meshes", mesh))
            image = make_image(bpy, name, self.texture_width, self.texture_height, self.tiles)
            made.append(("images", image))
            mat = make_material(bpy, name, image)
            made.append(("materials", mat))
            mesh.materials.append(mat)
            ob = bpy.data.objects.new(name, mesh)
            made.append(("objects", ob))
            summary = atlas.summary
            ob[STORE_KEY] = model_store.store(
                ex.model, textures, resolution=self.resolution, deflection=self.deflection, groups=ex.groups,
                options=self._options(),
                sources=[s.to_list() for s in ex.sources], charts=atlas.charts, seam_states=atlas.seam_states,
                seam_pairs=[[s["a"], s["b"]] for s in atlas.seams],
                atlas_scale=atlas.atlas_scale,
                figures={"patches": summary["patches"], "charts": summary["charts"],
                         "l2_stretch": summary["metrics"]["l2_stretch"],
                         "linf_stretch": summary["metrics"]["linf_stretch"],
                         "within_tolerance": summary["within_tolerance"],
                         "packing_efficiency": summary["packing_efficiency"]})
            context.collection.objects.link(ob)
        except Exception:
            _remove_blocks(made)
            raise
        # An atlas made again from its sources takes the old one's place and name.
        for old_name in self._replaces:
            old = bpy.data.objects.get(old_name)
            if old is not None and old is not ob:
                bpy.data.objects.remove(old)
                ob.name = old_name
        if context.mode != 'OBJECT':  # from the Edit Mode UV menu: the new object is selected in Object Mode
            bpy.ops.object.mode_set(mode='OBJECT')
        # The atlas lies on its sources: shown together they z-fight.
        for src in ex.objects:
            if src.name in context.view_layer.objects:
                src.hide_set(self.hide_sources)
        _select_only(context, ob)
        return self._report_figures(context, ex, atlas, summary, name, ob)

    def _report_figures(self, context, ex, atlas, summary, name, ob):
        """The run's figures into the scene's settings (the panel) and the report."""
        s = context.scene.nurbs_atlas
        s.last_patches = summary["patches"]
        s.last_skipped = len(ex.skipped)
        s.last_charts = summary["charts"]
        s.last_l2 = summary["metrics"]["l2_stretch"]
        s.last_linf = summary["metrics"]["linf_stretch"]
        s.last_packing = summary["packing_efficiency"]
        within = summary["within_tolerance"]
        s.last_threshold = within["threshold"]
        s.last_within_area = within["area"]
        s.last_within_angle = within["angle"]
        s.last_area_levels = [level["area"] for level in within["levels"]]
        s.last_angle_levels = [level["angle"] for level in within["levels"]]
        s.last_texel_density = atlas.texels_per_mm(ex.model)
        s.last_seconds = summary["seconds"]["total"]
        s.last_message = (f"{summary['patches']} patches → {summary['charts']} charts, "
                          f"L2 {s.last_l2:.4f}, L∞ {s.last_linf:.2f}, within {s.last_threshold:.0%}: "
                          f"area {s.last_within_area:.1%}, angles {s.last_within_angle:.1%}, "
                          f"packing {s.last_packing:.2f}"
                          + (f" over {self.tiles} UDIM tiles" if self.tiles > 1 else "")
                          + f", {s.last_texel_density:.2f} px/mm, "
                          f"{s.last_seconds:.2f} s")
        self.report({'INFO'}, f"{name}: {s.last_message}")
        empty = sorted(set(range(1001, 1001 + self.tiles)) - set(summary["chart_udim"]))
        if empty:
            self.report({'WARNING'}, f"{name}: UDIM tiles {', '.join(map(str, empty))} hold no chart (every tile is as "
                                     "large as the largest chart needs): fewer tiles, or a smaller threshold for "
                                     "smaller charts, fills them")
        # A patch stretched over 2 is named, with what may avoid it.
        l2 = [atlas.patch_metrics(p)["l2_stretch"] for p in range(summary["patches"])]
        labels = [patch_label(ex, p) for p in range(len(l2))]
        for message in figures.stretch_warnings(l2, labels, self.strictness):
            self.report({'WARNING'}, message)
        return ob

    def _build(self, model, run_context):
        return native().build_atlas(model, context=run_context, **self._options())

    # -- entry points ------------------------------------------------------------------------------
    def execute(self, context):
        self._take_defaults(context)
        try:
            ex = self._prepare(context)
            if ex is None:
                return {'CANCELLED'}
            atlas = self._build(ex.model, native().RunContext(0))
            self._finish(context, ex, atlas)
        except NativeUnavailable as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        except ValueError as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        return {'FINISHED'}

    def invoke(self, context, event):
        """Interactive: the atlas is built in a worker thread (the native code releases
        the GIL); Esc cancels within one work unit and leaves the scene as it was."""
        self._take_defaults(context)
        try:
            self._ex = self._prepare(context)
        except (NativeUnavailable, ValueError) as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        if self._ex is None:
            return {'CANCELLED'}
        self._ctx = native().RunContext(0)
        _start_in_background(self, context, "atlas", lambda: self._build(self._ex.model, self._ctx))
        self._show_progress(context)
        return {'RUNNING_MODAL'}

    def _show_progress(self, context):
        """The stage and percentage in the status bar and the sidebar (redrawn each tick)."""
        pct = int(100 * self._ctx.progress)
        context.window_manager.progress_update(pct)
        RUNNING["atlas"] = (self._ctx.stage or "starting", pct)
        context.workspace.status_text_set(f"NURBS Atlas: {RUNNING['atlas'][0]} {pct} % (Esc to cancel)")
        _redraw_panels(context)

    def _stop_work(self):
        self._ctx.cancel()

    def _end(self, context):
        super()._end(context)
        RUNNING.pop("atlas", None)
        _redraw_panels(context)

    def modal(self, context, event):
        if event.type == 'ESC':
            self._stop(context)
            self.report({'WARNING'}, "atlas cancelled; nothing was changed")
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        self._show_progress(context)
        if self._thread.is_alive():
            return {'RUNNING_MODAL'}
        self._end(context)
        error = self._result.get("error")
        if error is not None:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        try:
            self._finish(context, self._ex, self._result["atlas"])
        except (ValueError, RuntimeError) as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        return {'FINISHED'}


class NURBS_ATLAS_OT_retessellate(TessellationOptions, bpy.types.Operator):
    """Tessellate an atlas mesh again at another resolution (NURBS splines) or deflection (CAD models): the same UVs at the same (u,v), no new atlas"""

    bl_idname = "nurbs_atlas.retessellate"
    bl_label = "Retessellate Atlas"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _active_atlas(cls, context)

    def execute(self, context):
        ob = context.active_object
        old = ob.data
        try:
            model, textures, data = model_store.load(ob[STORE_KEY])
            # Atlases stored before groups were kept: every patch tessellated per knot span.
            grps = data.get("groups") or [{"kind": "surface", "patches": list(range(model.patch_count))}]
            level = self.subd_level if self.subd_level >= 0 else None
            if level is not None:
                for g in grps:
                    if g["kind"] == "subd":
                        g["level"] = level
            mesh = _atlas_mesh(old.name, data["model"], grps, textures, model_store.patch_charts(data),
                               self.resolution, self.deflection)
        except (ValueError, NativeUnavailable) as exc:
            self.report({'ERROR'}, f"{ob.name!r}: {exc}")
            return {'CANCELLED'}
        for mat in old.materials:
            mesh.materials.append(mat)
        ob.data = mesh
        if old.users == 0:
            bpy.data.meshes.remove(old)
        data["resolution"] = self.resolution
        data["deflection"] = self.deflection
        data["groups"] = grps
        ob[STORE_KEY] = json.dumps(data)
        self.report({'INFO'}, f"{ob.name}: {len(mesh.polygons)} triangles at resolution {self.resolution}"
                              + (f", CAD deflection {self.deflection:g}" if any(g["kind"] == "cad" for g in grps)
                                 else "")
                              + (f", subdivision level {', '.join(sorted({str(g['level']) for g in grps if g['kind'] == 'subd'}))}"
                                 if any(g["kind"] == "subd" for g in grps) else ""))
        return {'FINISHED'}


class NURBS_ATLAS_OT_export_pattern(bpy.types.Operator):
    """Write the sewing pattern of the active atlas: every chart a piece at true size (mm), cut seams labelled and notched on both sides, as SVG and DXF; optionally nested on a roll of material, with a seam allowance; a PNG picture beside it"""

    bl_idname = "nurbs_atlas.export_pattern"
    bl_label = "Export Sewing Pattern"
    bl_options = {'REGISTER'}

    filepath: bpy.props.StringProperty(subtype='FILE_PATH', default="pattern.svg")
    filter_glob: bpy.props.StringProperty(default="*.svg;*.dxf", options={'HIDDEN'})
    file_format: bpy.props.EnumProperty(
        name="Format",
        items=[('SVG', "SVG", "A drawing at true size, for printing and pattern software"),
               ('DXF', "DXF", "Closed polylines in millimetres on layers, for cutting plotters and CNC knives"),
               ('BOTH', "SVG and DXF", "Both, side by side")],
        default='BOTH')
    roll_width: bpy.props.FloatProperty(
        name="Roll Width (mm)", min=0.0, max=1e6, default=0.0,
        description="Nest the pieces on a roll of material this wide, as short as possible, turned only as far as "
                    "the atlas' alignment strictness allows (strong: grain along the roll); 0 keeps the atlas layout")
    gap: bpy.props.FloatProperty(name="Gap (mm)", min=0.0, max=1000.0, default=5.0,
                                 description="Space between nested pieces")
    seam_allowance: bpy.props.FloatProperty(
        name="Allowance (mm)", min=0.0, max=1000.0, default=0.0,
        description="Seam allowance: cut this far outside the sewing line (mitred corners); the sewing line "
                    "stays, dashed")

    @classmethod
    def poll(cls, context):
        return _active_atlas(cls, context)

    def invoke(self, context, event):
        self.filepath = bpy.path.ensure_ext(bpy.path.clean_name(context.active_object.name), ".svg")
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        ob = context.active_object
        path = bpy.path.abspath(self.filepath)
        base = path[:-4] if path.lower().endswith((".svg", ".dxf")) else path
        written = []
        try:
            model, textures, data = model_store.load(ob[STORE_KEY])
            if "seam_states" not in data:
                raise ValueError("stored atlas data: expected seam states (generate the atlas again)")
            options = data.get("options", {})
            pattern = native().sewing_pattern(
                model, textures, model_store.patch_charts(data), data["seam_states"], data["atlas_scale"],
                strictness=options.get("strictness", "NONE"), direction=tuple(options.get("direction", (0, 0, 1))),
                roll_width=self.roll_width, gap=self.gap, seam_allowance=self.seam_allowance,
                texture_size=stored_texture_size(options))
            if self.file_format in {'SVG', 'BOTH'}:
                with open(base + ".svg", "w", encoding="utf-8") as f:
                    f.write(pattern.svg())
                written.append(base + ".svg")
            if self.file_format in {'DXF', 'BOTH'}:
                pattern.write_dxf(base + ".dxf")
                written.append(base + ".dxf")
            with open(base + ".png", "wb") as f:
                f.write(pattern.png(1024))
            written.append(base + ".png")
        except (ValueError, OSError, RuntimeError, NativeUnavailable) as exc:
            self.report({'ERROR'}, f"{ob.name!r}: {exc}")
            return {'CANCELLED'}
        layout = (f"nested on a {pattern.width:.0f} mm roll: {pattern.length:.0f} mm used, yield {pattern.yield_:.0%}"
                  if pattern.nested else "in the atlas layout")
        self.report({'INFO'}, f"sewing pattern of {pattern.pieces} pieces {layout}: " + ", ".join(written))
        return {'FINISHED'}


class IMPORT_SCENE_OT_nurbs_atlas_cad(_BackgroundJob, bpy.types.Operator):
    """Import a CAD model (STEP, IGES, BRep) keeping its exact trimmed NURBS: a mesh from Open CASCADE's mesher with the nurbs_patch and nurbs_uv attributes; Generate Atlas works on it"""

    bl_idname = "import_scene.nurbs_atlas_cad"
    bl_label = "Import CAD (NURBS Atlas)"
    bl_options = {'REGISTER', 'UNDO'}

    filepath: bpy.props.StringProperty(subtype='FILE_PATH')
    filter_glob: bpy.props.StringProperty(default="*.step;*.stp;*.iges;*.igs;*.brep", options={'HIDDEN'})
    deflection: option_property("deflection")

    def invoke(self, context, event):
        # The reader loads Open CASCADE while the user picks a file.
        cad_process.warm_up()
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def execute(self, context):
        """Reads the file in a child process (core.cad_process): a file that crashes or
        hangs Open CASCADE is reported and the scene stays as it was. With a window the
        read runs in the background (Esc stops it); in background mode it is waited for."""
        self._path = bpy.path.abspath(self.filepath)
        if bpy.app.background or context.window is None:
            try:
                cad = cad_process.read_cad(self._path, self.deflection, timeout=preferences.cad_time_limit(context))
            except (ValueError, NativeUnavailable) as exc:
                self.report({'ERROR'}, str(exc))
                return {'CANCELLED'}
            return self._finish_import(context, cad)
        self._stopping = threading.Event()
        limit = preferences.cad_time_limit(context)
        _start_in_background(self, context, "cad", lambda: cad_process.read_cad(
            self._path, self.deflection, timeout=limit, cancelled=self._stopping.is_set))
        context.workspace.status_text_set(f"NURBS Atlas: reading {os.path.basename(self._path)} (Esc to stop)")
        return {'RUNNING_MODAL'}

    def _stop_work(self):
        self._stopping.set()

    def modal(self, context, event):
        if event.type == 'ESC':
            self._stop(context)
            self.report({'WARNING'}, f"{os.path.basename(self._path)}: import cancelled; nothing was changed")
            return {'CANCELLED'}
        if event.type != 'TIMER' or self._thread.is_alive():
            return {'PASS_THROUGH'} if event.type != 'TIMER' else {'RUNNING_MODAL'}
        self._end(context)
        error = self._result.get("error")
        if error is not None:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        return self._finish_import(context, self._result["cad"])

    def _finish_import(self, context, cad):
        path = self._path
        for face, reason in cad.skipped:
            self.report({'WARNING'}, f"{os.path.basename(path)}: face {face} skipped: {reason}")
        for note in cad.split_notes:
            self.report({'WARNING'}, f"{os.path.basename(path)}: {note}")
        data = cad.data
        if not data["patches"]:
            self.report({'ERROR'}, f"{os.path.basename(path)}: no usable face")
            return {'CANCELLED'}
        t = cad.mesh
        colours = [tuple(p["colour"]) if p.get("colour") else None for p in data["patches"]]
        factor = units.cad_into_scene(data, context.scene)
        name = os.path.splitext(os.path.basename(path))[0]
        made = []
        try:
            # Open CASCADE's triangles run counter-clockwise in (u,v); a reversed face's outside is the other side.
            front = np.array([-1 if p["reversed"] else 1 for p in data["patches"]], dtype=np.int64)
            tris = wound_triangles(t["triangles"], t["triangle_patch"], front)
            mesh = build_mesh(bpy, name, t["positions"] * factor, t["parameters"], None, tris,
                              t["triangle_patch"], uv_layer=False)
            made.append(("meshes", mesh))
            ob = bpy.data.objects.new(name, mesh)
            made.append(("objects", ob))
            ob[CAD_KEY] = json.dumps(data)
            ob[BREP_KEY] = cad.brep.decode("ascii")
            ob["nurbs_atlas_source"] = path
            for mat in face_colour_materials(bpy, mesh, name, colours):
                made.append(("materials", mat))
            context.collection.objects.link(ob)
        except Exception:
            _remove_blocks(made)
            raise
        _select_only(context, ob)
        split = f", {cad.split_faces} closed faces cut into quarter turns" if cad.split_faces else ""
        self.report({'INFO'}, f"{name}: {cad.faces} faces ({cad.trimmed_faces} trimmed), "
                              f"{len(cad.skipped)} skipped{split}, {len(mesh.polygons)} triangles")
        return {'FINISHED'}


def menu_import(self, context):
    self.layout.operator(IMPORT_SCENE_OT_nurbs_atlas_cad.bl_idname, text="CAD model (NURBS Atlas) (.step, .iges, .brep)")
