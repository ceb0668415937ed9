"""Every topic of a run log in one table: name, encoding, schema and what it carries.

This table is the single source of truth: the writer registers exactly these channels at start-up,
the reader decodes them by name, and the README's topic table is generated from it
(`python -c "from executive.runlog.topics import markdown_table as t; print(t())"`).

Frames: `base` is the robot base frame (metres), `camera` the colour camera's optical frame
(x right, y down, z forward, the convention Foxglove expects for `CameraCalibration`),
`end_effector` the gripper's tool frame.
"""

from __future__ import annotations

from dataclasses import dataclass

FRAME_BASE = "base"
FRAME_CAMERA = "camera"
FRAME_END_EFFECTOR = "end_effector"


@dataclass(frozen=True)
class Topic:
    """One channel: `encoding` is "protobuf" (a Foxglove well-known schema) or "json" (jsonschema)."""

    name: str
    encoding: str
    schema: str
    description: str


# Topic names, referenced by the writer, the reader and the replay command.
RUN_STATUS = "/run/status"
TICK = "/executive/tick"
BLACKBOARD = "/executive/blackboard"
DECISION = "/executive/decision"
COLOR_IMAGE = "/camera/color/image"
COLOR_CALIBRATION = "/camera/color/calibration"
DEPTH_IMAGE = "/camera/depth/image"
DEPTH_CALIBRATION = "/camera/depth/calibration"
ANNOTATIONS = "/perception/annotations"
DETECTIONS = "/perception/detections"
ADJACENCY = "/perception/adjacency"
JOINT_STATES = "/robot/joint_states"
GRIPPER = "/robot/gripper"
TF = "/tf"
TRAJECTORY = "/plan/trajectory"
SCENE_OBJECTS = "/scene/objects"
LOG = "/log"

TOPICS: tuple[Topic, ...] = (
    Topic(RUN_STATUS, "json", "executive.RunStatus", "run start and end: the final status, the number of ticks"),
    Topic(TICK, "json", "executive.TickSnapshot",
          "every tick: root status, the tree's tip, every visited node (uid, parent, name, node ID, status, "
          "feedback message, time spent)"),
    Topic(BLACKBOARD, "json", "executive.BlackboardActivity",
          "every tick with blackboard traffic: keys read and written and their values (summarised when large)"),
    Topic(DECISION, "json", "executive.Decision",
          "each decision: its kind, the chosen option, every candidate with its score and the reasons"),
    Topic(COLOR_IMAGE, "protobuf", "foxglove.CompressedImage", "each perception: the colour image (JPEG by default)"),
    Topic(COLOR_CALIBRATION, "protobuf", "foxglove.CameraCalibration", "each perception: the colour intrinsics"),
    Topic(DEPTH_IMAGE, "protobuf", "foxglove.RawImage",
          "each perception: depth aligned to colour, 16UC1 millimetres (0 = no reading) or 32FC1 metres, "
          "optionally downsampled"),
    Topic(DEPTH_CALIBRATION, "protobuf", "foxglove.CameraCalibration",
          "each perception: the intrinsics at the depth image's resolution"),
    Topic(ANNOTATIONS, "protobuf", "foxglove.ImageAnnotations",
          "each perception: detection boxes with labels, grasp rectangles as polygons, the chosen target and "
          "grasp highlighted (drawn on the colour image)"),
    Topic(DETECTIONS, "json", "executive.Perception",
          "each perception, exactly: detections, grasp rectangles, object ids, target, chosen grasp, intrinsics "
          "and camera pose (what counterfactual replay feeds to another tree)"),
    Topic(ADJACENCY, "json", "executive.Adjacency",
          "each perception with reasoning: object ids and A[i][j] = P(object i rests on object j)"),
    Topic(JOINT_STATES, "protobuf", "foxglove.JointStates",
          "continuously: arm joint names, positions (rad), velocities (rad/s)"),
    Topic(GRIPPER, "json", "executive.GripperState", "continuously: finger positions and whether it holds an object"),
    Topic(TF, "protobuf", "foxglove.FrameTransforms",
          "continuously and at each perception: base→camera, base→end_effector"),
    Topic(TRAJECTORY, "protobuf", "foxglove.SceneUpdate",
          "each plan: the planned end-effector path as a line strip in the base frame"),
    Topic(SCENE_OBJECTS, "protobuf", "foxglove.SceneUpdate",
          "twin runs: the objects as cubes, cylinders and spheres with poses, colours and labels"),
    Topic(LOG, "protobuf", "foxglove.Log", "log lines of the executive (level, text, source)"),
)

TOPICS_BY_NAME: dict[str, Topic] = {t.name: t for t in TOPICS}


def markdown_table() -> str:
    """The README's topic table, generated from TOPICS."""
    lines = ["| topic | encoding | schema | content |", "|---|---|---|---|"]
    for t in TOPICS:
        lines.append(f"| `{t.name}` | {t.encoding} | `{t.schema}` | {t.description} |")
    return "\n".join(lines)
