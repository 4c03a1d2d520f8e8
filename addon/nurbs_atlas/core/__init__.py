"""Plain Python parts of the add-on: no bpy, testable outside Blender."""
