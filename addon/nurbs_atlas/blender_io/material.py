"""The image to paint on and a material wired to it (Image Texture → Principled BSDF
Base Color, UVs from the "NURBS Atlas" layer), so that Texture Paint works at once; an
imported CAD model's face colours as materials."""

import numpy as np

from .mesh_out import PATCH_ATTRIBUTE, UV_LAYER


GREY = (0.8, 0.8, 0.8, 1.0)


def make_image(bpy, name, width, height, tiles=1):
    """A blank image of width × height pixels to paint; with tiles > 1 a tiled (UDIM) image
    of that many tiles, 1001 onwards, each width × height and filled (a tile without pixels
    cannot be painted)."""
    image = bpy.data.images.new(name, width=width, height=height, alpha=False, tiled=tiles > 1)
    image.generated_type = 'BLANK'
    image.generated_color = GREY
    if tiles > 1:
        fill = dict(number=1002, count=tiles - 1, fill=True, color=GREY, generated_type='BLANK',
                    width=width, height=height, float=False, alpha=False)
        if hasattr(bpy.context, "temp_override"):
            with bpy.context.temp_override(edit_image=image):
                bpy.ops.image.tile_add(**fill)
        else:  # Blender before 3.2: a context dictionary
            bpy.ops.image.tile_add({"edit_image": image}, **fill)
        missing = [t.number for t in image.tiles if tuple(t.size) != (width, height)]
        if len(image.tiles) != tiles or missing:
            bpy.data.images.remove(image)
            raise RuntimeError(f"the tiled image {name!r} could not be made: tiles {missing} have no pixels")
    return image


def use_nodes(bpy, mat):
    """Gives a new material its node tree: Blender 5.0 always has one (and deprecates
    use_nodes), earlier versions make it on use_nodes = True."""
    if bpy.app.version < (5, 0, 0):
        mat.use_nodes = True


def make_material(bpy, name, image):
    mat = bpy.data.materials.new(name)
    use_nodes(bpy, mat)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = next(n for n in nodes if n.type == 'BSDF_PRINCIPLED')
    tex = nodes.new('ShaderNodeTexImage')
    tex.image = image
    tex.location = (bsdf.location.x - 320, bsdf.location.y)
    uvmap = nodes.new('ShaderNodeUVMap')
    uvmap.uv_map = UV_LAYER
    uvmap.location = (tex.location.x - 220, tex.location.y - 40)
    links.new(uvmap.outputs['UV'], tex.inputs['Vector'])
    links.new(tex.outputs['Color'], bsdf.inputs['Base Color'])
    nodes.active = tex  # Texture Paint paints the active image node
    return mat


def face_colour_materials(bpy, mesh, name, colours):
    """The file's face colours (per patch (r, g, b) or None) as materials: one per distinct
    colour, assigned per triangle by its patch (faces without a colour keep the first
    slot's default). Returns the new ones."""
    distinct = sorted({c for c in colours if c is not None})
    if not distinct:
        return []
    made = []
    slot = {}
    if any(c is None for c in colours):
        mat = bpy.data.materials.new(f"{name} (no colour)")
        made.append(mat)
        mesh.materials.append(mat)
    for c in distinct:
        mat = bpy.data.materials.new(f"{name} #{''.join(f'{round(255 * x):02x}' for x in c)}")
        mat.diffuse_color = (*c, 1.0)
        use_nodes(bpy, mat)
        bsdf = mat.node_tree.nodes.get("Principled BSDF")
        if bsdf is not None:
            bsdf.inputs["Base Color"].default_value = (*c, 1.0)
        made.append(mat)
        slot[c] = len(mesh.materials)
        mesh.materials.append(mat)
    patch_slot = np.array([slot.get(c, 0) for c in colours], dtype=np.int32)
    face_patch = np.empty(len(mesh.polygons), dtype=np.int32)
    mesh.attributes[PATCH_ATTRIBUTE].data.foreach_get("value", face_patch)
    mesh.polygons.foreach_set("material_index", patch_slot[face_patch])
    return made
