"""What the simulation accepts, and why: a request that could not end, or could not fit
in memory, is refused before anything runs. One owner for every bound that recipes,
courses, the CLI and the episode configs check.

Each bound is ``(low, high)``, inclusive, in the unit its name says.
"""

from __future__ import annotations

# a walk: the adaptive gait makes ~0.018 m/s, so 100 m is ~1.5 h of simulated time
WALK_DISTANCE_M = (1e-3, 100.0)
# a path walk: as long as a walk may be; a corner every 10 cm of the longest at most
PATH_WAYPOINTS = (2, 1000)
# a course: the thesis track is 18 m; 100 m of blocks is ~8,000 geoms at 0.8 m width
COURSE_LENGTH_M = (0.1, 100.0)
COURSE_WIDTH_M = (0.3, 5.0)
STRIP_M = (0.0, 10.0)  # start pad, end strips
WALL_HEIGHT_M = (0.0, 1.0)
# a patch map: square cells; at most this many cells (each up to a few hundred geoms)
PATCH_CELL_M = (0.1, 5.0)
PATCH_CELLS = 400
# the Xtion Pro Live: 1280 x 1024 colour at most, 30 frames/s
IMAGE_WIDTH_PX = (16, 1280)
IMAGE_HEIGHT_PX = (16, 1024)
FRAME_RATE_HZ = (0.01, 30.0)
# localization drift: beyond these the estimate is no localization at all
DRIFT_M_PER_M = (0.0, 1.0)
YAW_DRIFT_RAD_PER_M = (0.0, 1.0)
JITTER_M = (0.0, 1.0)
# an aerial pass: above the robot's height, below the room's; a scan of minutes, not days
AERIAL_HEIGHT_M = (0.3, 20.0)
AERIAL_SPEED_M_S = (0.01, 10.0)
AERIAL_PITCH_DEG = (10.0, 90.0)
LANE_SPACING_M = (0.1, 10.0)
# an episode's frames: a VGA colour + depth pair is ~0.5 MB of PNG, so ~50 GB at most
EPISODE_FRAMES = 100_000
# an env's scene pool: scenes kept across (terrain, difficulty) pairs, least recently used
# dropped first; a 3 m blocks scene holds ~1.3 MB, so the pool stays within ~130 MB
SCENE_POOL_SCENES = 96
SEED = (0, 2**63 - 1)
# a robot's record (a generated or imported walk): a legged robot that carries a camera and
# its battery, from a 50 g micro-hexapod to a 1 t walking machine
ROBOT_MASS_KG = (0.05, 1000.0)
# its battery line: a mobile robot's pack is at most 60 V (safety extra-low voltage), and
# no battery of such a robot sustains 1 kA; a power topic in W within the product
BATTERY_VOLTAGE_V = (1e-3, 60.0)
BATTERY_CURRENT_A = (-1000.0, 1000.0)
POWER_W = (0.0, 60_000.0)
