# SPDX-License-Identifier: GPL-3.0-or-later
"""Baking a plan: it becomes NLA strips of the in-place clips, root-motion keys and a pose track on the
character object (or a crowd member), followed by a quality report measured on the evaluated result."""

import json
import math

import bpy
import numpy as np

from ..animation import clip_data, foot_lock, pose_bake
from ..motion_planner import clips, trajectory
from ..motion_planner.geometry import ObstacleSet, rect_distance
from ..summaries import POP_LIMIT
from .owned import (
    BAKE_PREFIX,
    POSE_TRACK,
    PRE_BAKE_KEY,
    ROOT_TRACK,
    TRACK_NAMES,
    clear_bake,
    pose_action_name,
    root_action_name,
    set_baked_frame_end,
)
from .plan_problem import changes
from .reading import SceneError, prepare
from .routes import route_figures
from .units import scene_fps, unit_scale

SKATE_SPEED = 0.3  # m/s: a planted foot moving faster than this skates
FLIP_DEGREES = 90.0  # a bone turning further than this from one frame to the next flips
STRAIGHT = 0.999  # a leg whose hip and ankle are this share of its length apart is straight
FLOAT_M = 0.02  # a planted foot this far above where its clip has it floats
PHASE_WINDOW_S = 1.0  # the frames either side of a transition that choosing a cycle's phase looks at (at least)
PHASE_MARGIN_S = 0.5  # baked round them too, so that how a window's bake begins and ends is not judged
PHASE_STEPS = 24  # at most this many phases of a cycle are tried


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
        self.phase = 0.0  # action frames into its cycle from which the segment plays it (see loop_phases)

    def pose_at(self, t):
        tau = np.clip((np.asarray(t, float) - self.start_time) * self.speed, 0.0, self.motion.duration)
        return trajectory.world_path(
            self.motion, self.data["turn"], self.data["position"], self.data["heading"], tau
        ), tau

    def action_frame(self, t):
        frame = self.item.frame_start + (np.asarray(t, float) - self.start_time) * self.speed * self.item.source_fps
        if not self.phase:
            return frame
        start, period = self.item.frame_start, self.item.frame_end - self.item.frame_start
        return start + np.mod(frame - start + self.phase, period)

    def pieces(self):
        """[(first scene frame, action frame start, action frame end)]: the segment's one strip, or two where
        it plays its cycle from ``phase`` on and wraps round to the cycle's start."""
        start, end = self.item.frame_start, self.item.frame_end
        if not self.phase:
            return [(self.start, start, end)]
        wrap = self.start + (end - start - self.phase) * self.scale
        if wrap >= self.end - 1e-6:
            return [(self.start, start + self.phase, start + self.phase + (self.end - self.start) / self.scale)]
        return [(self.start, start + self.phase, end), (wrap, start, start + (self.end - wrap) / self.scale)]

    def shortest_piece(self):
        """Scene frames of the shortest of :meth:`pieces`."""
        firsts = [first for first, _, _ in self.pieces()] + [self.end]
        return min(b - a for a, b in zip(firsts, firsts[1:]))


def _segments(context, problem, plan):
    settings = context.scene.motion_planner
    items = {m.name: m for m in settings.motions}
    motions = {m.name: m for m in problem.motions}
    fps = scene_fps(context.scene)
    out = []
    for data in plan["segments"]:
        item = items.get(data["motion"])
        if item is None:
            raise SceneError(
                f"the plan uses motion \"{data['motion']}\", which is no longer in the library: plan again"
            )
        out.append(Segment(data, item, motions[data["motion"]], fps, context.scene.frame_start))
    return out


def _write_root_motion(context, armature, segments, frame0, frame_end, scale, start_heading):
    """Key the character object along the planned root path, every frame; the yaw turns from the
    object's own start rotation by the plan's heading change, whatever its forward axis."""
    fps = scene_fps(context.scene)
    frames = np.arange(frame0, frame_end + 1, dtype=float)
    t = (frames - frame0) / fps
    x, y, heading = np.empty_like(t), np.empty_like(t), np.empty_like(t)
    for i, s in enumerate(segments):  # the first also before it starts (a crowd member's start delay)
        inside = t >= s.start_time - 1e-9 if i else np.ones(len(t), bool)
        if i + 1 < len(segments):
            inside &= t < segments[i + 1].start_time - 1e-9
        (px, py, ph), _ = s.pose_at(t[inside])
        x[inside], y[inside], heading[inside] = px, py, ph
    heading[t < segments[0].start_time - 1e-9] = start_heading  # standing as it started, before any turn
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
    clip_data.write_curve(
        bag, "rotation_euler", 2, frames, base.z + np.radians(heading - start_heading), "Object Transforms"
    )
    track = armature.animation_data.nla_tracks.new()
    track.name = ROOT_TRACK
    strip = clip_data.new_strip(track, f"{BAKE_PREFIX} root", action, frame0)
    strip.action_frame_start, strip.action_frame_end = frame0, frame_end
    strip.frame_start_ui = frame0
    return action, (frames, x, y, heading)


class Bake:
    """What one character's pose bake is made of; :meth:`pose` bakes it (or a window of its frames) with the
    segments' phases as they are."""

    def __init__(self, armature, segments, index, t, world, fps, blend_frames, unit, feet, lock):
        self.armature, self.segments, self.index, self.t, self.world = armature, segments, index, t, world
        self.fps, self.blend_frames, self.unit, self.feet, self.lock = fps, blend_frames, unit, feet, lock

    def pose(self, rows=None):
        """The BakedPose of every frame, or of the consecutive frames ``rows`` (it reads times as a frame
        apart: a window with a hole would be posed at the wrong times after it)."""
        if rows is not None and np.any(np.diff(rows) != 1):
            raise ValueError("a pose bake takes consecutive frames")
        rows = slice(None) if rows is None else rows
        pose = pose_bake.BakedPose(
            self.armature, self.segments, self.index[rows], self.t[rows], self.fps, self.blend_frames, self.unit
        )
        if self.lock:
            pose.lock_feet(self.world[rows], self.feet)
        return pose


def loop_chains(segments):
    """[(first, last)]: the runs of segments playing one gait cycle back to back that meet another motion
    (before or after them)."""
    chains, n = [], 0
    while n < len(segments):
        m = n
        while m + 1 < len(segments) and segments[m + 1].item.name == segments[n].item.name:
            m += 1
        if segments[n].item.kind in clips.CYCLIC_KINDS and (n > 0 or m + 1 < len(segments)):
            chains.append((n, m))
        n = m + 1
    return chains


def _widened(mask, frames):
    """``mask`` grown by ``frames`` either side."""
    out = mask.copy()
    for k in range(1, frames + 1):
        out[k:] |= mask[:-k]
        out[:-k] |= mask[k:]
    return out


def defects(bake, pose, rows, judged, reference):
    """(joint steps over POP_LIMIT times ``reference``, other defects, largest joint step over
    ``reference``) of what a viewer would see go wrong in the frames ``rows[judged]`` of ``pose``, a bake
    of the frames ``rows`` (consecutive); the other defects are skating planted-foot pairs and floating
    and overstretched foot frames (``reference``, m: the clips' own largest step)."""
    world = bake.world[rows]
    pairs = judged[:-1] & judged[1:]
    steps = _joint_steps(pose.pose[:, :, :3, 3])[pairs] * pose.size * pose.unit
    pops = int((steps > POP_LIMIT * reference).sum())
    count = 0
    playing = pose.playing_masks(bake.feet)
    ones = np.ones((len(world), 1))
    for foot in bake.feet:
        i = pose.names.index(foot)
        shown = np.einsum("fij,fj->fi", world, np.c_[pose.pose[i][:, :3, 3], ones])[:, :3] * pose.unit
        clip = np.einsum("fij,fj->fi", world, np.c_[pose.raw[i][:, :3, 3], ones])[:, :3] * pose.unit
        speed = np.hypot(*np.diff(shown[:, :2], axis=0).T) * bake.fps
        count += int((pairs & contact_interior(playing[foot]) & (speed > SKATE_SPEED)).sum())
        count += int((judged & contact_inside(playing[foot]) & (shown[:, 2] - clip[:, 2] > FLOAT_M)).sum())
        chain = foot_lock.leg_chain(bake.armature, foot)
        if chain is not None:
            count += int((judged & _overstretched(pose.pose, pose.raw, pose.names, pose.names, chain)).sum())
    return pops, count, float(steps.max() / reference) if len(steps) else 0.0


def _wraps(bake, chain):
    """(F,) the frames, a blend either side, where a segment of ``chain`` played from its phase wraps round
    from its cycle's end to its start (no transition blends there: the cycle's own seam shows)."""
    out = np.zeros(len(bake.t), bool)
    for s in chain:
        pieces = s.pieces()
        if len(pieces) > 1:
            wrap = s.start_time + (pieces[1][0] - s.start) / bake.fps
            out |= np.abs(bake.t - wrap) <= (bake.blend_frames + 2) / bake.fps
    return out


def loop_phases(bake):
    """Bake the pose; where a gait cycle meets another motion and the transition shows :func:`defects`,
    play the cycle from the phase (in steps of a scene frame, at most PHASE_STEPS of them) that shows the
    fewest pops, then the fewest other defects, then the smallest largest step, measured on a bake of
    the frames round its transitions and its wraps. A cycle loops, so every segment of the run plays it
    from that phase on and wraps round inside, unblended: where the cycle's end pose is far from its
    start pose, that wrap pops, and the phase loses to one that does not. The root, on its own track,
    follows the plan whatever the pose. Without foot locking the clips play as the plan cuts them.
    Returns the final BakedPose."""
    segments = bake.segments
    steps = {}
    for s in segments:  # the clips' own largest joint step, as the report's pose pop has it
        key = (s.item.name, s.speed)
        if key not in steps:
            steps[key] = _clip_step(bake.armature, s, bake.fps, bake.unit)
    reference = max(steps.values())
    pose, stale = bake.pose(), False
    everything = np.arange(len(bake.t))
    margin = int(round(PHASE_MARGIN_S * bake.fps))
    for first, last in loop_chains(segments) if reference > 0 and bake.lock else []:
        chain = segments[first : last + 1]
        reach = max(PHASE_WINDOW_S, chain[0].duration, chain[-1].duration)
        joints = ([chain[0].start_time] if first > 0 else []) + (
            [segments[last + 1].start_time] if last + 1 < len(segments) else []
        )
        near = np.zeros(len(bake.t), bool)  # the frames judged
        for joint in joints:
            near |= np.abs(bake.t - joint) <= reach
        if stale:
            pose, stale = bake.pose(), False
        pops, count, _ = defects(bake, pose, everything, near, reference)
        if pops + count == 0:
            continue
        item = chain[0].item
        step = chain[0].speed * item.source_fps / bake.fps  # action frames per scene frame
        period = item.frame_end - item.frame_start
        step *= max(1, math.ceil(period / step / PHASE_STEPS))
        best_phase, best = 0.0, None
        for phase in np.arange(0.0, period - step / 2, step):
            for s in chain:
                s.phase = float(phase)
            if any(s.shortest_piece() < 1.0 for s in chain):
                continue  # a strip of less than a frame, for the NLA editor to show and a script to read
            judged = near | _wraps(bake, chain)
            window = np.nonzero(_widened(judged, margin))[0]  # a margin baked round them, and what lies between:
            rows = np.arange(window[0], window[-1] + 1)  # a bake of consecutive frames
            pops, count, largest = defects(bake, bake.pose(rows), rows, judged[rows], reference)
            score = (pops, count, largest if phase else -math.inf)  # the plan's own phase unless another is better
            if best is None or score < best:
                best_phase, best = float(phase), score
        for s in chain:
            s.phase = best_phase
        stale = best_phase != 0.0
    return bake.pose() if stale else pose


def check_bakeable(armature):
    """Refuse a character whose object the bake cannot key (SceneError says what to change)."""
    if armature.rotation_mode not in {'XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX'}:
        raise SceneError(
            f"the character \"{armature.name}\" uses {armature.rotation_mode} rotation; set its rotation "
            "mode to XYZ Euler so the bake can key its heading"
        )
    tilted = abs(armature.rotation_euler.x) > 1e-6 or abs(armature.rotation_euler.y) > 1e-6
    if tilted and armature.rotation_mode != 'XYZ':
        raise SceneError(
            f"the character \"{armature.name}\" is rotated about X or Y in {armature.rotation_mode} "
            "order; use XYZ Euler so that its heading is a turn about the world's Z axis"
        )
    if armature.parent is not None:
        raise SceneError(
            f"the character \"{armature.name}\" is parented to \"{armature.parent.name}\": clear the "
            "parent (keeping the transform) so the bake can key its root motion in world space"
        )
    animation = armature.animation_data
    if animation is not None and animation.action is not None:
        raise SceneError(
            f"the character \"{armature.name}\" has an active action (\"{animation.action.name}\") that "
            "would override the bake: push it down to the NLA or unassign it"
        )


def plan_segments(context, problem, plan):
    """The plan's segments for the bake; raises SceneError where a motion cannot be played."""
    segments = _segments(context, problem, plan)
    for s in segments:
        if s.item.inplace_action is None:
            raise SceneError(f"motion \"{s.item.name}\" has no in-place action: register it again")
    return segments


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
    check_bakeable(armature)
    data, problem = prepare(context)
    if settings.last_plan_problem:
        changed = changes(settings.last_plan_problem, data)
        if changed:
            raise SceneError(
                f"the scene has changed since Plan Path ({'; '.join(changed)}): the plan no longer fits it, "
                "press Plan Path again"
            )
    segments = plan_segments(context, problem, plan)
    planned, pose, frame_end = bake_keys(context, armature, problem, plan, segments)
    set_baked_frame_end(scene, frame_end)
    wm = context.window_manager
    wm.progress_begin(0, 2)  # the report steps through every frame of the evaluated scene
    try:
        wm.progress_update(1)
        report = quality_report(context, armature, problem, segments, planned, pose)
        report |= route_figures(problem, plan, planned, scene.frame_start, scene_fps(scene))
    finally:
        wm.progress_end()
    settings.last_report = json.dumps(report)
    return report


def bake_keys(context, armature, problem, plan, segments):
    """Replace the character's bake with the plan's strips, root keys and pose track; returns (planned root
    (frames, x, y, heading), the BakedPose, last baked frame)."""
    scene = context.scene
    settings = scene.motion_planner
    clear_bake(armature)
    armature[PRE_BAKE_KEY] = [v for row in armature.matrix_basis for v in row]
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
    _, planned = _write_root_motion(context, armature, segments, frame0, frame_end, scale, problem.start_heading)
    frames, x, y, heading = planned
    t = (frames - frame0) / fps
    index = playing_segments(segments, t)
    world = pose_bake.object_matrices(armature, x / scale, y / scale, np.radians(heading - problem.start_heading))
    feet = sorted({foot for s in segments for foot in pose_bake.contacts_of(s.item)})
    bake = Bake(armature, segments, index, t, world, fps, settings.crossfade_frames, scale, feet, settings.lock_feet)
    pose = loop_phases(bake)
    for i, s in enumerate(segments):  # the plan's cuts, for reading it in the NLA editor; the pose track shows
        for j, (first, action_start, action_end) in enumerate(s.pieces()):
            strip = clip_data.new_strip(  # a wrapped piece made where its track is free, then moved to its start
                tracks[i % 2],
                f"{BAKE_PREFIX} {i:03d}{' wrapped' if j else ''} {s.item.name}",
                s.item.inplace_action,
                math.ceil(first) if j else first,
            )
            strip.scale = 1.0
            strip.repeat = 1.0
            strip.action_frame_start, strip.action_frame_end = action_start, action_end
            strip.scale = s.scale
            strip.frame_start_ui = first
    action = pose.write(pose_action_name(armature), frames)
    track = animation.nla_tracks.new()
    track.name = POSE_TRACK
    strip = clip_data.new_strip(track, f"{BAKE_PREFIX} pose", action, frame0)
    strip.action_frame_start, strip.action_frame_end = frame0, frame_end
    strip.frame_start_ui = frame0
    strip.extrapolation = 'HOLD_FORWARD'  # past the plan's end the character holds its last pose
    animation.nla_tracks[ROOT_TRACK].strips[0].extrapolation = 'HOLD_FORWARD'
    return planned, pose, frame_end


def sample_evaluated(scene, armatures, frames):
    """{armature name: (world (F, 4, 4), armature-space bone matrices (B, F, 4, 4))} of the evaluated
    scene at ``frames``, in one pass over them for all the armatures (a crowd shares it)."""
    out = {a.name: (np.empty((len(frames), 4, 4)), np.empty((len(a.pose.bones), len(frames), 4, 4))) for a in armatures}
    current = scene.frame_current
    try:
        for k, frame in enumerate(frames):
            scene.frame_set(int(frame))
            for armature in armatures:
                world, shown = out[armature.name]
                world[k] = np.array(armature.matrix_world)
                flat = np.empty(16 * len(armature.pose.bones))
                armature.pose.bones.foreach_get("matrix", flat)
                shown[:, k] = flat.reshape(-1, 4, 4).swapaxes(1, 2)  # Blender's matrices are column-major
    finally:
        scene.frame_set(current)
    return out


def playing_segments(segments, t):
    """Index of the segment playing at each time (a transition belongs to the segment it leads into)."""
    index = np.searchsorted([s.start_time for s in segments], np.asarray(t) + 1e-9, side="right") - 1
    return np.clip(index, 0, len(segments) - 1)


def contact_inside(mask):
    """(F,) frames of the runs of ``mask`` without each run's first and last frame (the touch-down and the
    lift-off, where a foot legitimately moves)."""
    return mask & np.r_[False, mask[:-1]] & np.r_[mask[1:], False]


def contact_interior(mask):
    """(F - 1,) pairs (k, k + 1) of frames that both lie inside a contact (see :func:`contact_inside`)."""
    inner = contact_inside(mask)
    return inner[:-1] & inner[1:]


def _joint_steps(heads):
    """(F - 1,) largest step of any joint between consecutive frames; heads (B, F, 3)."""
    return np.linalg.norm(np.diff(heads, axis=1), axis=-1).max(axis=0)


def _turn_degrees(rotations):
    """(B, F - 1) angle each bone turns between consecutive frames; rotations (B, F, 3, 3)."""
    relative = np.swapaxes(rotations[:, :-1], -1, -2) @ rotations[:, 1:]
    cos = np.clip((np.trace(relative, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def _unit_rotations(matrices):
    return matrices[..., :3, :3] / np.linalg.norm(matrices[..., :3, :3], axis=-2)[..., None, :]


def _overstretched(shown, clip, names, clip_names, chain):
    """(F,) frames in which the bake pulls a leg straight (hip to ankle at 99.9% of its length or more)
    where its clip has it bent: what IK reaching for a foot out of reach does; shown, clip: (B, F, 4, 4)
    armature-space matrices."""
    thigh, shin, foot = chain[:3]

    def reach(matrices, order):
        hip, knee, ankle = (matrices[order.index(name)][:, :3, 3] for name in (thigh, shin, foot))
        return np.linalg.norm(ankle - hip, axis=-1), np.linalg.norm(knee - hip, axis=-1) + np.linalg.norm(
            ankle - knee, axis=-1
        )

    baked, length = reach(shown, names)
    own, _ = reach(clip, clip_names)
    return (baked >= STRAIGHT * length) & (own < STRAIGHT * length)


def _clip_step(armature, s, fps, scale):
    """The largest joint step (m) of the segment's in-place clip played on its own over its range at the
    segment's rate."""
    step = s.speed * s.item.source_fps / fps  # action frames per scene frame
    frames = np.arange(s.item.frame_start, s.item.frame_end + 1e-6, step)
    if len(frames) < 2:
        return 0.0
    size = max(abs(v) for v in armature.matrix_world.to_scale())
    _, _, _, inplace = clip_data.armature_pose(armature, s.item.inplace_action, frames)
    return float(_joint_steps(inplace[:, :, :3, 3]).max()) * scale * size


def _clip_alone(armature, s, fps, scale):
    """The clip played on its own over its range at the segment's rate: (largest joint step (m) of the
    in-place copy, and of the take itself: skating pairs, interior planted pairs)."""
    step = s.speed * s.item.source_fps / fps  # action frames per scene frame
    frames = np.arange(s.item.frame_start, s.item.frame_end + 1e-6, step)
    size = max(abs(v) for v in armature.matrix_world.to_scale())
    _, _, _, inplace = clip_data.armature_pose(armature, s.item.inplace_action, frames)
    largest = float(_joint_steps(inplace[:, :, :3, 3]).max()) * scale * size if len(frames) > 1 else 0.0
    names, _, _, take = clip_data.armature_pose(armature, s.item.action, frames)
    skating = planted = 0
    for foot, intervals in pose_bake.contacts_of(s.item).items():
        position = take[names.index(foot)][:, :3, 3] * scale * size
        speed = np.hypot(*np.diff(position[:, :2], axis=0).T) * fps
        pairs = contact_interior(pose_bake.planted(intervals, frames))
        planted += int(pairs.sum())
        skating += int((pairs & (speed > SKATE_SPEED)).sum())
    return largest, skating, planted


def quality_report(context, armature, problem, segments, planned, pose, sampled=None, clip_cache=None):
    """Figures from the evaluated scene (shared/spec/blender-api.md): plan deviation, clearance, foot
    skate, pose pops, rotation flips, floating feet and overstretched legs, in total and per strip.
    ``sampled``: the armature's (world, bone matrices) from :func:`sample_evaluated` from the start frame
    on (sampled here where None); ``clip_cache``: the clips' own figures, shared by a crowd."""
    scene = context.scene
    scale = unit_scale(scene)
    fps = scene_fps(scene)
    frames, px, py, _ = planned
    t = (frames - scene.frame_start) / fps
    feet = sorted({foot for s in segments for foot in pose_bake.contacts_of(s.item)})
    bones = list(armature.pose.bones)
    if sampled is None:
        sampled = sample_evaluated(scene, [armature], frames)[armature.name]
    world, shown = sampled[0][: len(frames)], sampled[1][:, : len(frames)]
    origin = world[:, :2, 3] * scale
    deviation = float(np.max(np.hypot(origin[:, 0] - px, origin[:, 1] - py)))
    names = [b.name for b in bones]
    to_metres = scale * max(abs(v) for v in armature.matrix_world.to_scale())
    heads_world = (
        np.einsum(
            "fij,bfj->bfi", world, np.concatenate([shown[:, :, :3, 3], np.ones(shown.shape[:2] + (1,))], axis=-1)
        )[..., :3]
        * scale
    )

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

    steps = _joint_steps(shown[:, :, :3, 3]) * to_metres  # pair k: frames k and k + 1
    raw_order = [pose.names.index(n) for n in names]
    # a flip the clip itself has is not the bake's; across a cut the clips' poses are not one clip's turn
    own = (_turn_degrees(_unit_rotations(pose.raw[raw_order])) > FLIP_DEGREES) & (index[:-1] == index[1:])
    flips = ((_turn_degrees(_unit_rotations(shown)) > FLIP_DEGREES) & ~own).sum(axis=0)
    clip_raw_z = {
        foot: np.einsum("fij,fj->fi", world, np.c_[pose.raw[pose.names.index(foot)][:, :3, 3], np.ones(len(frames))])[
            :, 2
        ]
        * scale
        for foot in feet
    }
    playing = pose.playing_masks(feet)
    floats = np.zeros(len(frames))
    for foot in feet:
        height = heads_world[names.index(foot)][:, 2] - clip_raw_z[foot]
        floats = np.maximum(floats, np.where(contact_inside(playing[foot]), height, 0.0))
    skate_pairs = {foot: contact_interior(mask) for foot, mask in playing.items()}
    skating_pairs = {
        foot: skate_pairs[foot]
        & (np.hypot(*np.diff(heads_world[names.index(foot)][:, :2], axis=0).T) * fps > SKATE_SPEED)
        for foot in feet
    }
    overstretched = np.zeros(len(frames), bool)
    for foot in feet:
        chain = foot_lock.leg_chain(armature, foot)
        if chain is not None:
            overstretched |= _overstretched(shown, pose.raw, names, pose.names, chain)
    clip_cache = {} if clip_cache is None else clip_cache
    rig = (armature.data.name, tuple(round(v, 9) for v in armature.matrix_world.to_scale()))
    clips = []
    for s in segments:  # a clip alone depends only on the clip, its rate and the rig
        key = (s.item.name, s.speed, rig)
        if key not in clip_cache:
            clip_cache[key] = _clip_alone(armature, s, fps, scale)
        clips.append(clip_cache[key])
    largest_clip_step = max(c[0] for c in clips)

    yaw = np.degrees(np.arctan2(world[:, 1, 0], world[:, 0, 0]))
    root_turns = np.abs((np.diff(yaw) + 180.0) % 360.0 - 180.0)  # pair k: frames k and k + 1

    per_strip = []
    for n, s in enumerate(segments):
        rows = np.nonzero(index == n)[0]
        pairs = rows[rows > 0] - 1  # the step into each of the strip's frames
        skating = sum(int(skating_pairs[f][pairs].sum()) for f in feet) if len(pairs) else 0
        planted = sum(int(skate_pairs[f][pairs].sum()) for f in feet) if len(pairs) else 0
        reference = max(clips[n][0], clips[n - 1][0] if n else 0.0)
        per_strip.append(
            {
                "motion": s.item.name,
                "start_frame": s.start,
                "frames": len(rows),
                "foot_skate_ratio": skating / planted if planted else 0.0,
                "clip_skate_ratio": clips[n][1] / clips[n][2] if clips[n][2] else 0.0,
                "pose_pop_ratio": float(steps[pairs].max() / reference) if len(pairs) and reference > 0 else 0.0,
                "rotation_flips": int(flips[pairs].sum()) if len(pairs) else 0,
                "foot_float_max_m": float(floats[rows].max()) if len(rows) else 0.0,
                "leg_overstretch_frames": int(overstretched[rows].sum()),
                "root_turn_max_deg": float(root_turns[pairs].max()) if len(pairs) else 0.0,
            }
        )
    total_planted = sum(int(p.sum()) for p in skate_pairs.values())
    total_skating = sum(int(p.sum()) for p in skating_pairs.values())
    clip_planted = sum(c[2] for c in clips)
    return {
        "frames": int(len(frames)),
        "strips": len(segments),
        "plan_deviation_max_m": deviation,
        "min_clearance_m": clearance if math.isfinite(clearance) else None,
        "foot_skate_ratio": total_skating / total_planted if total_planted else 0.0,
        "clip_skate_ratio": sum(c[1] for c in clips) / clip_planted if clip_planted else 0.0,
        "pose_pop_ratio": float(steps.max() / largest_clip_step) if len(steps) and largest_clip_step > 0 else 0.0,
        "rotation_flips": int(flips.sum()),
        "foot_float_max_m": float(floats.max()),
        "leg_overstretch_frames": int(overstretched.sum()),
        "root_turn_max_deg": float(root_turns.max()) if len(root_turns) else 0.0,
        "per_strip": per_strip,
    }
