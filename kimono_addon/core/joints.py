"""Driving-joint names: the 25 Kinect v2 ``JointType`` names the method was designed with."""
import re

KINECT_JOINTS = (
    "SpineBase", "SpineMid", "Neck", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
    "SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight",
)

DEFAULT_JOINTS = ("ShoulderRight", "ShoulderLeft", "ElbowRight", "ElbowLeft")

DEFAULT_THRESHOLD = 0.05


# A side word stands alone: not inside another word ("Bright", "Copyright", "Righteous").
_SIDE_WORDS = (
    re.compile(r"(?<![A-Za-z])(left|right)(?![a-z])"),
    re.compile(r"(Left|Right)(?![a-z])"),
    re.compile(r"(?<![A-Z])(LEFT|RIGHT)(?![A-Z])"),
)
_SWAP = {"left": "right", "right": "left", "Left": "Right", "Right": "Left", "LEFT": "RIGHT", "RIGHT": "LEFT"}


def mirror_name(name):
    """``ShoulderLeft`` <-> ``ShoulderRight``, ``upper_arm.L`` <-> ``upper_arm.R``, ``LeftArm`` <-> ``RightArm``.

    Returns the name unchanged where it has no side.
    """
    for pattern in _SIDE_WORDS:
        if pattern.search(name):
            return pattern.sub(lambda match: _SWAP[match.group(1)], name)
    for a, b in ((".L", ".R"), ("_L", "_R"), (".l", ".r"), ("_l", "_r")):
        if name.endswith(a):
            return name[: -len(a)] + b
        if name.endswith(b):
            return name[: -len(b)] + a
    return name
