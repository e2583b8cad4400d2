# SPDX-License-Identifier: GPL-3.0-or-later
"""The built-in demo character's skeleton and its procedurally made clips (numpy only).

Clips are made in the armature's space as pose matrices per bone and frame, with analytic two-bone
IK for the legs so that a planted foot stays planted while the hips move on, and arms that swing.
The character faces -Y: its forward is (0, -1, 0) and its left is (+1, 0, 0).
"""

import math

import numpy as np

FPS = 30.0
ANKLE_HEIGHT = 0.09
FORWARD = np.array([0.0, -1.0, 0.0])
LEFT = np.array([1.0, 0.0, 0.0])
UP = np.array([0.0, 0.0, 1.0])

THIGH, SHIN = 0.45, 0.44
HIP_REST = ANKLE_HEIGHT + THIGH + SHIN  # 0.98: the hips' height standing straight
HIP_WIDTH = 0.1
SHOULDER = (0.19, 1.42)  # lateral offset and height
UPPER_ARM, FOREARM = 0.28, 0.26

# name: (head, tail, parent, roll axis: the direction the bone's Z axis points to at rest)
BONES = {
    "hips": ((0, 0, HIP_REST), (0, 0, 1.07), None, FORWARD),
    "spine": ((0, 0, 1.07), (0, 0, 1.28), "hips", FORWARD),
    "chest": ((0, 0, 1.28), (0, 0, 1.45), "spine", FORWARD),
    "neck": ((0, 0, 1.45), (0, 0, 1.55), "chest", FORWARD),
    "head": ((0, 0, 1.55), (0, 0, 1.78), "neck", FORWARD),
}
for _side, _sign in (("L", 1.0), ("R", -1.0)):
    _x = _sign * HIP_WIDTH
    _sx = _sign * SHOULDER[0]
    BONES.update(
        {
            f"upper_arm.{_side}": ((_sx, 0, SHOULDER[1]), (_sx, 0, SHOULDER[1] - UPPER_ARM), "chest", FORWARD),
            f"forearm.{_side}": (
                (_sx, 0, SHOULDER[1] - UPPER_ARM),
                (_sx, 0, SHOULDER[1] - UPPER_ARM - FOREARM),
                f"upper_arm.{_side}",
                FORWARD,
            ),
            f"hand.{_side}": (
                (_sx, 0, SHOULDER[1] - UPPER_ARM - FOREARM),
                (_sx, 0, SHOULDER[1] - UPPER_ARM - FOREARM - 0.1),
                f"forearm.{_side}",
                FORWARD,
            ),
            f"thigh.{_side}": ((_x, 0, HIP_REST), (_x, 0, HIP_REST - THIGH), "hips", FORWARD),
            f"shin.{_side}": ((_x, 0, HIP_REST - THIGH), (_x, 0, ANKLE_HEIGHT), f"thigh.{_side}", FORWARD),
            f"foot.{_side}": ((_x, 0, ANKLE_HEIGHT), (_x, -0.14, 0.03), f"shin.{_side}", UP),
            f"toe.{_side}": ((_x, -0.14, 0.03), (_x, -0.21, 0.03), f"foot.{_side}", UP),
        }
    )

# Box sizes (width, depth) of the skin part around each bone; the length is the bone's.
SKIN = {
    "hips": (0.32, 0.2),
    "spine": (0.3, 0.18),
    "chest": (0.38, 0.22),
    "neck": (0.1, 0.1),
    "head": (0.2, 0.23),
    "upper_arm": (0.09, 0.09),
    "forearm": (0.08, 0.08),
    "hand": (0.06, 0.09),
    "thigh": (0.14, 0.15),
    "shin": (0.11, 0.11),
    "foot": (0.1, 0.05),
    "toe": (0.1, 0.04),
}


def frame_of(y_axis, z_hint):
    """A rotation whose Y axis is ``y_axis`` and whose Z axis is as close to ``z_hint`` as it can be."""
    y = y_axis / np.linalg.norm(y_axis)
    z = z_hint - np.dot(z_hint, y) * y
    z /= np.linalg.norm(z)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def rot_z(degrees):
    a = math.radians(degrees)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])


def rot_axis(axis, degrees):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    a = math.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * (k @ k)


def two_bone_ik(hip, ankle, bend_toward, upper=THIGH, lower=SHIN):
    """The knee position that puts the ankle at ``ankle``, bending toward a direction.

    Out of reach is a bug in the clip design, not something to paper over: a clamped leg slides.
    """
    d = ankle - hip
    if np.linalg.norm(d) > upper + lower - 1e-4:
        raise ValueError(f"ankle target {np.linalg.norm(d):.3f} m from the hip is out of the leg's reach")
    dist = np.linalg.norm(d)
    along = d / np.linalg.norm(d)
    a = (upper**2 - lower**2 + dist**2) / (2 * dist)
    b = math.sqrt(max(upper**2 - a**2, 0.0))
    perp = bend_toward - np.dot(bend_toward, along) * along
    perp /= np.linalg.norm(perp)
    return hip + along * a + perp * b, hip + along * dist


class Pose:
    """One frame's armature-space bone matrices, built from the hips down."""

    def __init__(self, rest):
        self.rest = rest
        self.m = {}

    def place(self, name, head, rotation):
        m = np.eye(4)
        m[:3, :3] = rotation
        m[:3, 3] = head
        self.m[name] = m

    def rigid(self, name, parent_rotation_delta):
        """A bone carried rigidly by its parent, with an extra rotation (armature space) on top."""
        parent = BONES[name][2]
        offset = np.linalg.inv(self.rest[parent]) @ self.rest[name]
        m = self.m[parent] @ offset
        m[:3, :3] = parent_rotation_delta @ m[:3, :3]
        self.m[name] = m
        return m


def make_pose(rest, hips_pos, yaw, lean, ankles, foot_pitch, arm_swing, elbow, spine_twist=0.0, feet_yaw=0.0):
    """Bone matrices for a frame.

    hips_pos: (3,) armature-space hips head; yaw: degrees of the whole body about Z (0 = facing -Y);
    lean: forward lean in degrees; ankles: {'L': (3,), 'R': (3,)} ankle targets; foot_pitch:
    {'L': deg, 'R': deg} toe-down pitch; arm_swing: {'L': deg, 'R': deg} forward swing; elbow: bend deg.
    """
    pose = Pose(rest)
    body = rot_z(yaw)
    forward, left = body @ FORWARD, body @ LEFT
    torso = rot_axis(left, -lean) @ body  # leaning forward pitches the torso about the left axis
    pose.place("hips", hips_pos, torso @ rest["hips"][:3, :3])
    spine = pose.rigid("spine", rot_z(spine_twist))
    chest = pose.rigid("chest", rot_z(spine_twist))
    pose.rigid("neck", rot_z(-2 * spine_twist))
    pose.rigid("head", np.eye(3))
    del spine, chest
    for side in ("L", "R"):
        shoulder = pose.m["chest"] @ np.linalg.inv(rest["chest"]) @ np.r_[rest[f"upper_arm.{side}"][:3, 3], 1.0]
        # The arm swings about the body's left axis: turning the torso-carried rest frame about it keeps
        # the roll continuous wherever the arm points (a frame aimed at "forward" flips past horizontal).
        upper = rot_axis(left, -arm_swing[side]) @ torso @ rest[f"upper_arm.{side}"][:3, :3]
        pose.place(f"upper_arm.{side}", shoulder[:3], upper)  # positive swing: the hand goes forward
        elbow_pos = shoulder[:3] + upper[:, 1] * UPPER_ARM
        lower = rot_axis(left, -(arm_swing[side] + elbow)) @ torso @ rest[f"forearm.{side}"][:3, :3]
        pose.place(f"forearm.{side}", elbow_pos, lower)
        pose.place(f"hand.{side}", elbow_pos + lower[:, 1] * FOREARM, lower)

        hip = pose.m["hips"] @ np.linalg.inv(rest["hips"]) @ np.r_[rest[f"thigh.{side}"][:3, 3], 1.0]
        knee, ankle = two_bone_ik(hip[:3], np.asarray(ankles[side], float), forward)
        pose.place(f"thigh.{side}", hip[:3], frame_of(knee - hip[:3], forward))
        pose.place(f"shin.{side}", knee, frame_of(ankle - knee, forward))
        # Feet point the way the character travels, not the way its hips sway, so a planted foot is still.
        travel = rot_z(feet_yaw)
        pitch = rot_axis(travel @ LEFT, -foot_pitch[side]) @ travel
        pose.place(f"foot.{side}", ankle, pitch @ rest[f"foot.{side}"][:3, :3])
        toe_head = ankle + pitch @ (rest[f"toe.{side}"][:3, 3] - rest[f"foot.{side}"][:3, 3])
        pose.place(f"toe.{side}", toe_head, travel @ rest[f"toe.{side}"][:3, :3])
    return pose.m


def _smooth(u):
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3 - 2 * u)


def gait_foot(side, t, stride, period, duty, lift):
    """(ankle position, toe pitch, planted) of one foot of a periodic gait at time t.

    The left foot's stance starts at phase 0, the right's half a cycle later; in stance the foot is
    planted where the hips pass over it mid-stance, in swing it arcs forward one stride.
    """
    phase, sign = (0.0, 1.0) if side == "L" else (0.5, -1.0)
    p = t / period - phase
    k = math.floor(p)
    u = p - k  # 0..1 within this foot's cycle; stance first
    plant = stride * (k + phase + duty / 2.0)
    if u < duty:
        f, z, pitch, planted = plant, ANKLE_HEIGHT, 0.0, True
    else:
        s = (u - duty) / (1.0 - duty)
        f = plant + stride * _smooth(s)
        z = ANKLE_HEIGHT + lift * math.sin(math.pi * s)
        pitch, planted = 20.0 * math.sin(math.pi * s), False
    return sign * HIP_WIDTH * LEFT + f * FORWARD + z * UP, pitch, planted


def gait(rest, *, speed, period, duty, lift, reach, lean, arm_swing, elbow, times):
    """A periodic gait: per foot, planted during its stance, swinging forward in an arc otherwise.

    The hips vault over the legs like an inverted pendulum: at each frame they are as high as both
    legs allow at ``reach`` times their full length, so the knees stay nearly straight in stance.
    """
    stride = speed * period
    leg = (THIGH + SHIN) * reach
    feet, planted = [], []  # per frame: (ankle targets, foot pitch); the hips' allowed height
    for t in times:
        ankles, pitch = {}, {}
        for side in ("L", "R"):
            ankles[side], pitch[side], _ = gait_foot(side, t, stride, period, duty, lift)
        feet.append((ankles, pitch))
        hip_f = speed * t
        planted.append(
            min(a[2] + math.sqrt(max(leg**2 - (hip_f - np.dot(a, FORWARD)) ** 2, 0.0)) for a in ankles.values())
        )
    hz = np.array(planted)
    frames = []
    for t, (ankles, pitch), z in zip(times, feet, hz):
        swing = math.sin(2 * math.pi * t / period)
        hips = speed * t * FORWARD + 0.015 * swing * LEFT + z * UP
        frames.append(
            make_pose(
                rest,
                hips,
                3.0 * swing,
                lean,
                ankles,
                pitch,
                {"L": -arm_swing * swing, "R": arm_swing * swing},
                elbow,
                spine_twist=-4.0 * swing,
            )
        )
    return frames


def idle_clip(rest, duration=2.0):
    times = np.arange(0, round(duration * FPS) + 1) / FPS
    frames = []
    for t in times:
        breath = math.sin(2 * math.pi * t / duration)
        ankles = {"L": HIP_WIDTH * LEFT + ANKLE_HEIGHT * UP, "R": -HIP_WIDTH * LEFT + ANKLE_HEIGHT * UP}
        hips = (HIP_REST - 0.03 + 0.006 * breath) * UP + 0.01 * breath * LEFT
        frames.append(
            make_pose(
                rest,
                hips,
                0.0,
                2.0 + breath,
                ankles,
                {"L": 0.0, "R": 0.0},
                {"L": 3.0 * breath, "R": -3.0 * breath},
                10.0,
            )
        )
    return times, frames


# Where the clips join: the gaits' cycles start (and end) in the left foot's mid-stance, the pose of
# a walk nearest to standing, so idle, walk, jog and jump all meet in like poses (frames at 30 fps).
WALK_JOIN = 9 / FPS
JOG_JOIN = 5 / FPS


def walk_clip(rest, extra=0.5):
    period = 1.0
    times = np.arange(round(-extra * FPS), round((period + extra) * FPS) + 1) / FPS
    return (
        times,
        gait(
            rest,
            speed=1.3,
            period=period,
            duty=0.58,
            lift=0.08,
            reach=0.97,
            lean=4.0,
            arm_swing=22.0,
            elbow=15.0,
            times=times,
        ),
        period,
    )


JOG = dict(speed=2.5, period=0.8, duty=0.38, lift=0.18, reach=0.93, lean=10.0, arm_swing=35.0, elbow=70.0)


def jog_clip(rest, extra=0.4):
    period = JOG["period"]
    times = np.arange(round(-extra * FPS), round((period + extra) * FPS) + 1) / FPS
    return times, gait(rest, times=times, **JOG), period


JUMP_SPEED = 3.0  # faster than the jog it starts from: a running jump accelerates into the take-off
JUMP_TAKE_OFF, JUMP_LANDING, JUMP_END = 0.08, 0.9, 1.2
JUMP_RISE = 0.75
TUCK = np.array([-0.05, 0.42])  # tucked ankles: this far behind and below the hips


def _jog_foot(side, t):
    """A jog foot at jog time JOG_JOIN + t, relative to where the jog's root is at JOG_JOIN."""
    stride = JOG["speed"] * JOG["period"]
    ankle, _, planted = gait_foot(side, JOG_JOIN + t, stride, JOG["period"], JOG["duty"], JOG["lift"])
    return ankle - JOG["speed"] * JOG_JOIN * FORWARD, planted


def jump_clip(rest):
    """A running jump that starts and ends in the jog's own pose where its cycle starts (left foot in
    mid-stance), so that jog -> jump -> jog blend like poses: push off from the planted left foot, fly
    with both legs tucked, land on the right foot, then the left, into the jog's stride."""
    speed = JUMP_SPEED
    times = np.arange(0, round(JUMP_END * FPS) + 1) / FPS
    flight = JUMP_LANDING - JUMP_TAKE_OFF
    g = 8.0 * JUMP_RISE / flight**2
    jog_start = gait(rest, times=[JOG_JOIN], **JOG)[0]
    base_height = jog_start["hips"][2, 3]
    take_off_l = _jog_foot("L", 0.0)[0]
    end_root = speed * JUMP_END
    end_l = _jog_foot("L", 0.0)[0] + end_root * FORWARD  # planted there from its touch-down on
    end_r = _jog_foot("R", 0.0)[0] + end_root * FORWARD
    land_r = -HIP_WIDTH * LEFT + speed * JUMP_LANDING * FORWARD + ANKLE_HEIGHT * UP
    l_down, r_lift_off = JUMP_END - 0.12, JUMP_LANDING + 0.15
    frames = []
    for t in times:
        root_f = speed * t
        if t <= JUMP_TAKE_OFF:
            hz = base_height - 0.05 * math.sin(math.pi * t / JUMP_TAKE_OFF)
        elif t < JUMP_LANDING:
            s = t - JUMP_TAKE_OFF
            hz = base_height + g * s * (flight - s) / 2.0
        else:
            hz = base_height - 0.08 * math.sin(math.pi * (t - JUMP_LANDING) / (JUMP_END - JUMP_LANDING))
        hips = root_f * FORWARD + hz * UP
        tucked = {
            side: sign * HIP_WIDTH * LEFT + (root_f + TUCK[0]) * FORWARD + (hz - TUCK[1]) * UP
            for side, sign in (("L", 1.0), ("R", -1.0))
        }
        s = t - JUMP_TAKE_OFF
        # left: planted until take-off, tucked in flight, down to its jog stance spot before the end
        if t <= JUMP_TAKE_OFF:
            left = take_off_l
        elif t < JUMP_LANDING:
            left = take_off_l + (tucked["L"] - take_off_l) * _smooth(s / 0.05)
        else:
            left = tucked["L"] + (end_l - tucked["L"]) * _smooth((t - JUMP_LANDING) / (l_down - JUMP_LANDING))
        # right: swinging on from the jog into the tuck, down under the hips to land, then the jog's swing
        if t <= JUMP_TAKE_OFF:
            jog_r = _jog_foot("R", t)[0]
            right = jog_r + (tucked["R"] - jog_r) * _smooth(t / JUMP_TAKE_OFF)
        elif t < JUMP_LANDING:
            right = tucked["R"] + (land_r - tucked["R"]) * _smooth((s - (flight - 0.1)) / 0.1)
        elif t <= r_lift_off:
            right = land_r
        else:
            right = land_r + (end_r - land_r) * _smooth((t - r_lift_off) / (JUMP_END - r_lift_off))
        tuck = 0.0 if t <= JUMP_TAKE_OFF or t >= JUMP_LANDING else min(_smooth(s / 0.08), _smooth((flight - s) / 0.1))
        arms = 60.0 * tuck
        frames.append(
            make_pose(
                rest,
                hips,
                0.0,
                JOG["lean"],
                {"L": left, "R": right},
                {"L": 10.0 * tuck, "R": 10.0 * tuck},
                {"L": arms, "R": arms},
                JOG["elbow"] - 30.0 * tuck,
            )
        )
    return times, frames
