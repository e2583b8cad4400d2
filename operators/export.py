# SPDX-License-Identifier: GPL-3.0-or-later
"""Export: the baked character, or every baked crowd member, as one file a game engine takes as is
(see scene.exporting)."""

import bpy
from bpy.props import BoolProperty, EnumProperty, StringProperty

from ..animation import export_formats
from ..properties import EXPORT_TARGETS
from ..scene.crowds import baked_members
from ..scene.exporting import ExportError, export_character, export_crowd, has_bake


class MOTION_PLANNER_OT_export(bpy.types.Operator):
    """Export the baked character with the whole result as one animation, as the chosen engine expects it"""

    bl_idname = "motion_planner.export"
    bl_label = "Export"
    bl_options = {'REGISTER'}

    filepath: StringProperty(subtype='FILE_PATH', default="")
    format: EnumProperty(
        name="Format",
        default='GLTF',
        items=(('GLTF', "glTF Binary", "A .glb file"), ('FBX', "FBX", "An .fbx file")),
        description="File format (left unset, the target's own)",
    )
    target: EnumProperty(
        name="Target",
        default='GENERIC',
        items=EXPORT_TARGETS,
        description="The engine the file is for: sets axes, scale, root motion and names",
    )
    root_motion: EnumProperty(
        name="Root Motion",
        default='TARGET',
        items=(
            ('TARGET', "As the Target Expects", "Where the chosen engine looks for it"),
            ('OBJECT', "On the Object", "The armature node carries the root motion"),
            ('BONE', "On the Root Bone", "A root bone above the hips carries it (one is added where the rig has none)"),
        ),
    )
    animation_name: StringProperty(
        name="Animation Name",
        default="",
        description="The animation's name (empty: the scene's setting, or <character>_<scene>)",
    )
    crowd: BoolProperty(
        name="Crowd",
        default=False,
        description="Write every baked crowd member into one file, each with its own animation",
    )

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        armature = settings.character
        if baked_members(settings):
            return True
        crowd = " (or, for the crowd, Bake Crowd)" if settings.crowd is not None else ""
        if armature is None:
            cls.poll_message_set("Set the character first" + crowd)
            return False
        if not has_bake(armature):
            cls.poll_message_set("Bake to the timeline first" + crowd)
            return False
        return True

    def _format(self):
        if self.properties.is_property_set("format"):
            return self.format
        return export_formats.TARGETS[self.target].format

    def execute(self, context):
        try:
            if self.crowd:
                path, names, count = export_crowd(context, self.filepath, self._format(), self.target, self.root_motion)
                self.report(
                    {'INFO'},
                    f"Exported {path} ({count} characters, "
                    + ("one animation each)" if len(names) == count else f"in the take \"{names[0]}\")"),
                )
                return {'FINISHED'}
            path, name = export_character(
                context, self.filepath, self._format(), self.target, self.root_motion, self.animation_name
            )
        except ExportError as error:
            self.report({'ERROR'}, f"Cannot export: {error}")
            return {'CANCELLED'}
        except (RuntimeError, OSError) as error:  # the exporter itself failed (disk full, no permission, ...)
            self.report({'ERROR'}, f"Export failed: {error}")
            return {'CANCELLED'}
        self.report({'INFO'}, f"Exported {path} (animation \"{name}\")")
        return {'FINISHED'}

    def invoke(self, context, event):
        if not self.filepath:
            extension = ".glb" if self._format() == 'GLTF' else ".fbx"
            settings = context.scene.motion_planner
            crowd = self.crowd or settings.character is None  # poll lets a baked crowd through without one
            name = settings.crowd.name if crowd and settings.crowd else settings.character.name
            self.filepath = bpy.path.ensure_ext(bpy.path.display_name_sanitized(name), extension)
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}


_classes = (MOTION_PLANNER_OT_export,)


register, unregister = bpy.utils.register_classes_factory(_classes)
