"""Driving-joint names: the 25 Kinect v2 ``JointType`` names the method was designed with."""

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


def mirror_name(name):
    """``ShoulderLeft`` <-> ``ShoulderRight``, ``upper_arm.L`` <-> ``upper_arm.R``, ``LeftArm`` <-> ``RightArm``.

    Returns the name unchanged where it has no side.
    """
    for a, b in (("Left", "Right"), ("left", "right"), ("LEFT", "RIGHT")):
        if a in name:
            return name.replace(a, b)
        if b in name:
            return name.replace(b, a)
    for a, b in ((".L", ".R"), ("_L", "_R"), (".l", ".r"), ("_l", "_r")):
        if name.endswith(a):
            return name[: -len(a)] + b
        if name.endswith(b):
            return name[: -len(b)] + a
    return name
