"""The image to paint on and a material wired to it (Image Texture → Principled BSDF
Base Color, UVs from the "NURBS Atlas" layer), so that Texture Paint works at once."""

from .mesh_out import UV_LAYER


GREY = (0.8, 0.8, 0.8, 1.0)


def make_image(bpy, name, size, tiles=1):
    """A blank image of size × size pixels to paint; with tiles > 1 a tiled (UDIM) image of
    that many tiles, 1001 onwards, each size × size and filled (a tile without pixels
    cannot be painted)."""
    image = bpy.data.images.new(name, width=size, height=size, alpha=False, tiled=tiles > 1)
    image.generated_type = 'BLANK'
    image.generated_color = GREY
    if tiles > 1:
        fill = dict(number=1002, count=tiles - 1, fill=True, color=GREY, generated_type='BLANK',
                    width=size, height=size, float=False, alpha=False)
        if hasattr(bpy.context, "temp_override"):
            with bpy.context.temp_override(edit_image=image):
                bpy.ops.image.tile_add(**fill)
        else:  # Blender before 3.2: a context dictionary
            bpy.ops.image.tile_add({"edit_image": image}, **fill)
        missing = [t.number for t in image.tiles if tuple(t.size) != (size, size)]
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
