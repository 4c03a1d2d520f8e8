"""The image to paint on and a material wired to it (Image Texture → Principled BSDF
Base Color, UVs from the "NURBS Atlas" layer), so that Texture Paint works at once."""

from .mesh_out import UV_LAYER


def make_image(bpy, name, size):
    image = bpy.data.images.new(name, width=size, height=size, alpha=False)
    image.generated_type = 'BLANK'
    image.generated_color = (0.8, 0.8, 0.8, 1.0)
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
