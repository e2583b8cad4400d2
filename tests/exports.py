"""Helpers for tests that read exported files back into Blender."""


def reimport(bpy, path):
    """Import a .glb or .fbx the bake was exported to; returns (its armature, every new object)."""
    before = set(bpy.data.objects)
    if path.suffix == ".glb":
        assert bpy.ops.import_scene.gltf(filepath=str(path)) == {'FINISHED'}
    else:  # FBX stores time 0 at the first key; the importer's default anim_offset would add a frame
        assert bpy.ops.import_scene.fbx(filepath=str(path), anim_offset=0.0) == {'FINISHED'}
    new = [o for o in bpy.data.objects if o not in before]
    (armature,) = [o for o in new if o.type == 'ARMATURE']
    return armature, new
