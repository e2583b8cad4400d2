# SPDX-License-Identifier: GPL-3.0-or-later
"""Bake to Timeline: the plan becomes NLA strips of the in-place clips and root-motion keys on the
character object, followed by a quality report measured on the evaluated result."""

import json
import math

import bpy
import numpy as np

from ..motion_planner import trajectory
from ..motion_planner.geometry import ObstacleSet, rect_distance
from . import clip_data, foot_lock
from .motions import scene_fps
from .planning import prepare
from .scene_problem import SceneError, unit_scale

BAKE_PREFIX = "MP Bake"
TRACK_NAMES = (f"{BAKE_PREFIX} A", f"{BAKE_PREFIX} B")
ROOT_TRACK = f"{BAKE_PREFIX} Root"
SKATE_SPEED = 0.3  # m/s: a planted foot moving faster than this skates


FEET_TRACK = f"{BAKE_PREFIX} Feet"


def root_action_name(armature):
    return f"{BAKE_PREFIX} Root {armature.name}"


def feet_action_name(armature):
    return f"{BAKE_PREFIX} Feet {armature.name}"


def clear_bake(armature):
    """Remove our NLA tracks and actions from the character; nothing else."""
    animation = armature.animation_data
    if animation is not None:
        for track in list(animation.nla_tracks):
            if track.name.startswith(BAKE_PREFIX):
                animation.nla_tracks.remove(track)
    for name in (root_action_name(armature), feet_action_name(armature)):
        action = bpy.data.actions.get(name)
        if action is not None:
            bpy.data.actions.remove(action)


class Segment:
    """One planned segment with what the bake and the report need about it."""

    def __init__(self, data, item, motion, fps, frame0):
        self.data, self.item, self.motion = data, item, motion
        self.speed = data["speed"]
        self.start_time = data["start_time"]
        self.duration = motion.duration / self.speed
        self.start = frame0 + self.start_time * fps  # scene frames
        self.end = self.start + self.duration * fps
        self.scale = fps / (item.source_fps * self.speed)  # scene frames per action frame

    def pose_at(self, t):
        tau = np.clip((np.asarray(t, float) - self.start_time) * self.speed, 0.0, self.motion.duration)
        return trajectory.world_path(self.motion, self.data["turn"], self.data["position"], self.data["heading"],
                                     tau), tau

    def action_frame(self, t):
        return self.item.frame_start + (np.asarray(t, float) - self.start_time) * self.speed * self.item.source_fps


def _segments(context, problem, plan):
    settings = context.scene.motion_planner
    items = {m.name: m for m in settings.motions}
    motions = {m.name: m for m in problem.motions}
    fps = scene_fps(context.scene)
    out = []
    for data in plan["segments"]:
        item = items.get(data["motion"])
        if item is None:
            raise SceneError(f"the plan uses motion \"{data['motion']}\", which is no longer in the library: "
                             "plan again")
        out.append(Segment(data, item, motions[data["motion"]], fps, context.scene.frame_start))
    return out


def _crossfades(segments, crossfade):
    """Per segment, scene frames its strip reaches before its start and past its end."""
    before, after = [], []
    for i, s in enumerate(segments):
        keys = clip_data.key_range(s.item.inplace_action)
        room_before = (s.item.frame_start - keys[0]) * s.scale
        room_after = (keys[1] - s.item.frame_end) * s.scale
        before.append(0.0 if i == 0 else min(crossfade / 2.0, room_before))
        after.append(0.0 if i == len(segments) - 1 else min(crossfade / 2.0, room_after))
    for i in range(len(segments) - 2):  # strips two apart share a track: they must not overlap
        room = segments[i + 1].end - segments[i + 1].start - 1.0
        if after[i] + before[i + 2] > room:
            shrink = room / max(after[i] + before[i + 2], 1e-9)
            after[i] *= shrink
            before[i + 2] *= shrink
    return before, after


def _new_strip(track, name, action, start):
    strip = track.strips.new(name, int(math.floor(start)), action)
    slot = clip_data.object_slot(action)
    if slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    strip.blend_type = 'REPLACE'
    strip.use_auto_blend = False
    strip.extrapolation = 'NOTHING'
    strip.use_sync_length = False
    return strip


def _write_root_motion(context, armature, segments, frame0, frame_end, scale, start_heading):
    """Key the character object along the planned root path, every frame; the yaw turns from the
    object's own start rotation by the plan's heading change, whatever its forward axis."""
    fps = scene_fps(context.scene)
    frames = np.arange(frame0, frame_end + 1, dtype=float)
    t = (frames - frame0) / fps
    x, y, heading = np.empty_like(t), np.empty_like(t), np.empty_like(t)
    for i, s in enumerate(segments):
        inside = t >= s.start_time - 1e-9
        if i + 1 < len(segments):
            inside &= t < segments[i + 1].start_time - 1e-9
        (px, py, ph), _ = s.pose_at(t[inside])
        x[inside], y[inside], heading[inside] = px, py, ph
    heading = np.degrees(np.unwrap(np.radians(heading)))  # headings are unwrapped; keep the yaw continuous
    action = bpy.data.actions.new(root_action_name(armature))
    slot = action.slots.new('OBJECT', armature.name)
    bag = clip_data.ensure_channelbag(action, slot)
    base = armature.rotation_euler
    clip_data.write_curve(bag, "location", 0, frames, x / scale, "Object Transforms")
    clip_data.write_curve(bag, "location", 1, frames, y / scale, "Object Transforms")
    clip_data.write_curve(bag, "location", 2, frames, np.full(len(frames), armature.location.z), "Object Transforms")
    clip_data.write_curve(bag, "rotation_euler", 0, frames, np.full(len(frames), base.x), "Object Transforms")
    clip_data.write_curve(bag, "rotation_euler", 1, frames, np.full(len(frames), base.y), "Object Transforms")
    clip_data.write_curve(bag, "rotation_euler", 2, frames, base.z + np.radians(heading - start_heading),
                          "Object Transforms")
    track = armature.animation_data.nla_tracks.new()
    track.name = ROOT_TRACK
    strip = _new_strip(track, f"{BAKE_PREFIX} root", action, frame0)
    strip.action_frame_start, strip.action_frame_end = frame0, frame_end
    strip.frame_start_ui = frame0
    return action, (frames, x, y, heading)


def bake(context):
    """Bake the last plan onto the character; returns the quality report (dict). Raises SceneError."""
    scene = context.scene
    settings = scene.motion_planner
    armature = settings.character
    if armature is None:
        raise SceneError("set the character first")
    if not settings.last_plan:
        raise SceneError("there is no plan yet: press Plan Path first")
    plan = json.loads(settings.last_plan)
    if plan.get("status") != "found" or not plan.get("segments"):
        raise SceneError(f"the last plan did not reach the goal ({plan.get('status')}): plan again")
    if armature.rotation_mode not in {'XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX'}:
        raise SceneError(f"the character \"{armature.name}\" uses {armature.rotation_mode} rotation; set its rotation "
                         "mode to XYZ Euler so the bake can key its heading")
    tilted = abs(armature.rotation_euler.x) > 1e-6 or abs(armature.rotation_euler.y) > 1e-6
    if tilted and armature.rotation_mode != 'XYZ':
        raise SceneError(f"the character \"{armature.name}\" is rotated about X or Y in {armature.rotation_mode} "
                         "order; use XYZ Euler so that its heading is a turn about the world's Z axis")
    if armature.parent is not None:
        raise SceneError(f"the character \"{armature.name}\" is parented to \"{armature.parent.name}\": clear the "
                         "parent (keeping the transform) so the bake can key its root motion in world space")
    animation = armature.animation_data
    if animation is not None and animation.action is not None:
        raise SceneError(f"the character has an active action (\"{animation.action.name}\") that would override the "
                         "bake: push it down to the NLA or unassign it")
    _, problem = prepare(context)
    segments = _segments(context, problem, plan)
    for s in segments:
        if s.item.inplace_action is None:
            raise SceneError(f"motion \"{s.item.name}\" has no in-place action: register it again")

    clear_bake(armature)
    animation = armature.animation_data_create()
    scale = unit_scale(scene)
    fps = scene_fps(scene)
    frame0 = scene.frame_start
    frame_end = int(math.ceil(frame0 + plan["duration"] * fps - 1e-6))
    tracks = []
    for name in TRACK_NAMES:
        track = animation.nla_tracks.new()
        track.name = name
        tracks.append(track)
    before, after = _crossfades(segments, settings.crossfade_frames)
    for i, s in enumerate(segments):
        strip = _new_strip(tracks[i % 2], f"{BAKE_PREFIX} {i:03d} {s.item.name}", s.item.inplace_action, s.start)
        strip.scale = 1.0
        strip.repeat = 1.0
        strip.action_frame_start = s.item.frame_start - before[i] / s.scale
        strip.action_frame_end = s.item.frame_end + after[i] / s.scale
        strip.scale = s.scale
        strip.frame_start_ui = s.start - before[i]
        if i % 2:  # the upper track fades over the lower one at both ends
            strip.blend_in = before[i] + (after[i - 1] if i > 0 else 0.0)
            strip.blend_out = after[i] + (before[i + 1] if i + 1 < len(segments) else 0.0)
    _, planned = _write_root_motion(context, armature, segments, frame0, frame_end, scale, problem.start_heading)
    scene.frame_end = frame_end
    wm = context.window_manager
    wm.progress_begin(0, 3)  # the evaluated passes below step through every frame
    try:
        wm.progress_update(1)
        if settings.lock_feet:
            frames = planned[0]
            index = playing_segments(segments, (frames - frame0) / fps)
            feet = sorted({foot for s in segments for foot in _foot_contacts(s.item)})
            masks = {foot: planted_mask(segments, index, (frames - frame0) / fps, foot) for foot in feet}
            foot_lock.lock_feet(context, armature, frames, masks, feet_action_name(armature), FEET_TRACK)
        wm.progress_update(2)
        report = quality_report(context, problem, segments, planned)
    finally:
        wm.progress_end()
    settings.last_report = json.dumps(report)
    return report


def _foot_contacts(item):
    contacts = json.loads(item.contacts_json) if item.contacts_json else {}
    return {foot: np.asarray(intervals, float).reshape(-1, 2) for foot, intervals in contacts.items()}


def _planted(intervals, frames):
    frames = np.asarray(frames, float)
    if not len(intervals):
        return np.zeros(frames.shape, bool)
    return ((frames[:, None] >= intervals[None, :, 0] - 1e-6) & (frames[:, None] <= intervals[None, :, 1] + 1e-6)).any(1)


def playing_segments(segments, t):
    """Index of the segment playing at each time (crossfades belong to the segment they lead into)."""
    index = np.searchsorted([s.start_time for s in segments], np.asarray(t) + 1e-9, side="right") - 1
    return np.clip(index, 0, len(segments) - 1)


def planted_mask(segments, index, t, foot):
    """Per time, whether the playing clip has ``foot`` planted."""
    mask = np.zeros(len(t), bool)
    for n, s in enumerate(segments):
        rows = index == n
        contacts = _foot_contacts(s.item)
        if foot in contacts and rows.any():
            mask[rows] = _planted(contacts[foot], s.action_frame(np.asarray(t)[rows]))
    return mask


def _clip_skate(armature, s, frames_count, fps, scale):
    """Skate of the take itself played at the segment's rate: (skating pairs, planted pairs)."""
    t = s.start_time + np.arange(frames_count + 1) / fps
    action_frames = s.action_frame(t)
    names, _, _, pose = clip_data.armature_pose(armature, s.item.action, action_frames)
    skating = planted = 0
    for foot, intervals in _foot_contacts(s.item).items():
        position = pose[names.index(foot)][:, :3, 3] * scale
        speed = np.hypot(*np.diff(position[:, :2], axis=0).T) * fps
        mask = _planted(intervals, action_frames[:-1])
        planted += int(mask.sum())
        skating += int((mask & (speed > SKATE_SPEED)).sum())
    return skating, planted


def quality_report(context, problem, segments, planned):
    """Figures from the evaluated scene: plan deviation, clearance and foot skate (shared/spec/blender-api.md)."""
    scene = context.scene
    settings = scene.motion_planner
    armature = settings.character
    scale = unit_scale(scene)
    fps = scene_fps(scene)
    frames, px, py, _ = planned
    t = (frames - scene.frame_start) / fps
    feet = sorted({foot for s in segments for foot in _foot_contacts(s.item)})
    origin = np.empty((len(frames), 2))
    foot_pos = {foot: np.empty((len(frames), 2)) for foot in feet}
    current = scene.frame_current
    try:
        for k, frame in enumerate(frames):
            scene.frame_set(int(frame))
            world = armature.matrix_world
            origin[k] = (world.translation.x * scale, world.translation.y * scale)
            for foot in feet:
                p = world @ armature.pose.bones[foot].head
                foot_pos[foot][k] = (p.x * scale, p.y * scale)
    finally:
        scene.frame_set(current)
    deviation = float(np.max(np.hypot(origin[:, 0] - px, origin[:, 1] - py)))

    index = playing_segments(segments, t)
    obstacles = ObstacleSet(problem.obstacles)
    clearance = math.inf
    for i, obstacle in enumerate(obstacles.obstacles):
        cx, cy, angle = obstacles.poses_at(i, t)
        d = rect_distance(origin[:, 0], origin[:, 1], cx, cy, angle, obstacles.half[i, 0], obstacles.half[i, 1])
        d = d - problem.radius
        for k in range(len(t)):
            motion = segments[index[k]].motion
            if motion.airborne is not None and obstacle.height <= motion.clearance:
                tau = (t[k] - segments[index[k]].start_time) * segments[index[k]].speed
                if motion.airborne[0] < tau < motion.airborne[1]:
                    d[k] = math.inf
        clearance = min(clearance, float(np.min(d)))

    per_strip = []
    total_skate = total_planted = clip_total_skate = clip_total_planted = 0
    for n, s in enumerate(segments):
        rows = np.nonzero(index[:-1] == n)[0]
        skating = planted = 0
        contacts = _foot_contacts(s.item)
        for foot in feet:
            if foot not in contacts or not len(rows):
                continue
            speed = np.hypot(*(foot_pos[foot][rows + 1] - foot_pos[foot][rows]).T) * fps
            mask = _planted(contacts[foot], s.action_frame(t[rows]))
            planted += int(mask.sum())
            skating += int((mask & (speed > SKATE_SPEED)).sum())
        clip_skating, clip_planted = _clip_skate(armature, s, len(rows), fps, scale)
        total_skate, total_planted = total_skate + skating, total_planted + planted
        clip_total_skate, clip_total_planted = clip_total_skate + clip_skating, clip_total_planted + clip_planted
        per_strip.append({"motion": s.item.name, "start_frame": s.start, "frames": len(rows),
                          "foot_skate_ratio": skating / planted if planted else 0.0,
                          "clip_skate_ratio": clip_skating / clip_planted if clip_planted else 0.0})
    return {
        "frames": int(len(frames)),
        "strips": len(segments),
        "plan_deviation_max_m": deviation,
        "min_clearance_m": clearance if math.isfinite(clearance) else None,
        "foot_skate_ratio": total_skate / total_planted if total_planted else 0.0,
        "clip_skate_ratio": clip_total_skate / clip_total_planted if clip_total_planted else 0.0,
        "per_strip": per_strip,
    }


class MOTION_PLANNER_OT_bake(bpy.types.Operator):
    """Turn the last plan into NLA strips of the motions and root-motion keys on the character"""

    bl_idname = "motion_planner.bake"
    bl_label = "Bake to Timeline"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        settings = context.scene.motion_planner
        if settings.character is None:
            cls.poll_message_set("Set the character first")
            return False
        if not settings.last_plan:
            cls.poll_message_set("Plan a path first")
            return False
        if json.loads(settings.last_plan).get("status") != "found":
            cls.poll_message_set("The last plan did not reach the goal")
            return False
        return True

    def execute(self, context):
        try:
            report = bake(context)
        except SceneError as error:
            self.report({'ERROR'}, f"Cannot bake: {error}")
            return {'CANCELLED'}
        text = (f"Baked {report['strips']} strips over {report['frames']} frames: deviation "
                f"{report['plan_deviation_max_m'] * 1000:.2f} mm, clearance "
                f"{report['min_clearance_m'] if report['min_clearance_m'] is not None else float('inf'):.3f} m, "
                f"foot skate {report['foot_skate_ratio']:.3f} (clips alone {report['clip_skate_ratio']:.3f})")
        if bpy.app.background:
            print(json.dumps(report, indent=1))
        self.report({'INFO'}, text)
        return {'FINISHED'}


_classes = (MOTION_PLANNER_OT_bake,)
register, unregister = bpy.utils.register_classes_factory(_classes)
