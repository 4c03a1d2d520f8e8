"""Everything that touches bpy data."""
