"""cotbench and ROS: episodes out to bags (``export``), robots' bags in (``bags``), and the
tf tree both use (``tf``). Needs the ``[ros]`` extra (``rosbags``).

Conventions (REP 103 / 105): metres, radians, quaternions x y z w, optical frames z
forward and y down. The topics and frames of cotbench's own export are named here, once;
the import's defaults list them first, then those of common RGB-D drivers
(realsense2_camera, openni2), so an exported bag imports back with no flags.
"""

from __future__ import annotations

WORLD_FRAME = "world"
BASE_FRAME = "base_link"  # REP 105
CAMERA_FRAME = "camera_optical"

COLOUR_TOPIC = "/camera/color/image_raw"
DEPTH_TOPIC = "/camera/depth/image_raw"
CAMERA_INFO_TOPIC = "/camera/color/camera_info"
CAMERA_POSE_TOPIC = "/camera/pose"
BASE_POSE_TOPIC = "/base/pose"
BASE_ESTIMATE_TOPIC = "/base/pose_estimate"
BATTERY_TOPIC = "/battery"
JOINTS_TOPIC = "/joint_states"
SHEET_TOPIC = "/cotbench/sheet"  # sensor_msgs/Image 32FC2: a loose sheet's node displacements (m) per frame
EPISODE_TOPIC = "/cotbench/episode"  # std_msgs/String: the episode's name, kind, terrain and robot mass (JSON)

# what the import tries, in order, where no topic is given
COLOUR_TOPICS = (COLOUR_TOPIC, "/camera/rgb/image_raw", "/camera/color/image_raw/compressed",
                 "/camera/rgb/image_raw/compressed")
DEPTH_TOPICS = ("/camera/aligned_depth_to_color/image_raw", "/camera/depth_registered/image_raw", DEPTH_TOPIC,
                "/camera/aligned_depth_to_color/image_raw/compressedDepth",
                "/camera/depth_registered/image_raw/compressedDepth", DEPTH_TOPIC + "/compressedDepth")
CAMERA_INFO_TOPICS = (CAMERA_INFO_TOPIC, "/camera/rgb/camera_info")
BASE_POSE_TOPICS = (BASE_ESTIMATE_TOPIC, "/odometry/filtered", "/odom")  # else the tf chain to the base frame
BATTERY_TOPICS = (BATTERY_TOPIC, "/battery_state", "/battery/state")


def need_rosbags(command: str) -> None:
    """One line, not a traceback, where the extra is not installed."""
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise RosError(f"{command} needs rosbags: pip install 'cotbench[ros]'") from None


class RosError(RuntimeError):
    """A bag cannot be written or read; the message names it and what is wrong."""


def to_ns(t_s: float) -> int:
    return int(round(t_s * 1e9))


def stamp_s(stamp) -> float:
    """A ROS time (``builtin_interfaces/Time``, as rosbags gives ROS 1 and ROS 2 stamps) in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9
