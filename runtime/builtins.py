"""The worlds, agent kinds and perception modules that ship with cegis (metadata only).

Each property's declaration (unit, default, accepted range) is the one lint checks scenarios
against and the one the worlds and modules in runtime/sim read their values through.
Resource-sized values have upper limits: lanes (markings and traffic grow with them) and
camera images (render time and memory grow with their area).
"""

from cegis.runtime.plugin import AgentKindInfo, PerceptionInfo, Plugin, Quantity, WorldInfo

_POSE = (
    Quantity(
        "lane_offset",
        "m",
        "signed distance (positive to the left) of the rear axle's centre from its lane's centre",
        default=0.0,
    ),
    Quantity(
        "heading",
        "rad",
        "yaw in the road's frame (the road runs along +x; left positive)",
        default=0.0,
    ),
    Quantity("speed", "m/s", "forward speed", default=0.0, low=0.0),
)

# `width` and `height` of every camera module (CameraModule reads them; plugins may reuse them).
CAMERA_OPTIONS = (
    Quantity(
        "width", "", "camera image width in pixels (default 128)", low=16, high=1024, integer=True
    ),
    Quantity(
        "height", "", "camera image height in pixels (default 96)", low=12, high=768, integer=True
    ),
)

CAR = AgentKindInfo(
    name="Car",
    doc="A full-size car driven through its steering and brakes; holds its initial speed "
    "unless the controller brakes.",
    properties=(
        *_POSE,
        Quantity(
            "lane",
            "",
            "lane index, 0 is the rightmost",
            default=0,
            low=0,
            integer=True,
            below="lanes",
        ),
    ),
    observables=(*_POSE, Quantity("x", "m", "position along the road"), Quantity("y", "m")),
    actuators=(
        Quantity("steer", "rad", "front wheel angle, positive to the left"),
        Quantity("brake", "m/s^2", "commanded deceleration, >= 0"),
    ),
)

BLOCKADE = AgentKindInfo(
    name="Blockade",
    doc="Construction cones across lanes 0 and 1 (placed `ahead of ego by D`: D from the ego's "
    "front bumper to the cone line) with a broken-down car 7 m behind them.",
    properties=(
        Quantity(
            "car_hue",
            "",
            "hue of the broken car (cones are orange, about 0.07)",
            default=0.6,
            low=0.0,
            high=1.0,
        ),
        Quantity("car_yaw", "rad", "yaw of the broken car", default=0.0),
    ),
    observables=(
        Quantity("distance", "m", "from the ego's front bumper to the cone line"),
        Quantity(
            "car_hue", "", "hue of the broken car, constant (a world parameter a model may use)"
        ),
    ),
    actuators=(),
    single=True,
    placed=("ahead", "ego"),
)

FOLLOWER = AgentKindInfo(
    name="Follower",
    doc="A car behind the ego that knows where the cones are and brakes for them, not for the "
    "ego: optimally, from the start with the constant deceleration that stops its front bumper "
    "8.4 m before the cones.",
    properties=(Quantity("speed", "m/s", "initial speed", default=0.0, low=0.0),),
    observables=(
        Quantity("gap", "m", "from the follower's front bumper to the ego's rear bumper"),
        Quantity("speed", "m/s"),
    ),
    actuators=(),
    single=True,
    placed=("behind", "ego"),
)

STRAIGHT_ROAD = WorldInfo(
    name="pybullet.straight_road",
    doc="A long straight multi-lane road with painted lane markings.",
    factory="cegis.runtime.sim.worlds:StraightRoad",
    properties=(
        Quantity("lanes", "", "number of lanes", default=3, low=1, high=8, integer=True),
        Quantity("lane_width", "m", "width of each lane", default=3.5, low=2.0, high=8.0),
        Quantity("light", "", "scales the road's colours", default=1.0, low=0.0, high=4.0),
        Quantity("asphalt", "", "gray level of the asphalt", default=0.28, low=0.0, high=1.0),
    ),
    agent_kinds=("Car",),
    observables=(Quantity("road.heading", "rad", "direction of the road"),),
)

CONE_BLOCKADE = WorldInfo(
    name="pybullet.cone_blockade",
    doc="A road blocked by cones and a broken-down car; traffic in the free lane; a "
    "follower behind the ego.",
    factory="cegis.runtime.sim.worlds:ConeBlockade",
    properties=(
        Quantity(
            "traffic_speed", "m/s", "speed of the cars in the free lane", default=12.0, low=0.0
        ),
        Quantity(
            "lanes",
            "",
            "number of lanes (2 blocked, the others free)",
            default=3,
            low=3,
            high=8,
            integer=True,
        ),
    ),
    agent_kinds=("Car", "Blockade", "Follower"),
    observables=(Quantity("road.heading", "rad", "direction of the road"),),
)


def _cone_detector(name: str, cls: str, doc: str) -> PerceptionInfo:
    """A cone detector of runtime/sim/perception/cone_detector.py: class `cls`, reading the
    weights file `<name>.pt`."""
    return PerceptionInfo(
        name=name,
        doc=doc,
        factory=f"cegis.runtime.sim.perception.cone_detector:{cls}",
        unit="m",
        estimates="blockade.distance",
        worlds=("pybullet.cone_blockade",),
        options=CAMERA_OPTIONS,
        data=(f"cegis.runtime.sim:weights/{name}.pt",),
    )


BUILTINS = Plugin(
    worlds=(STRAIGHT_ROAD, CONE_BLOCKADE),
    agent_kinds=(CAR, BLOCKADE, FOLLOWER),
    perception=(
        PerceptionInfo(
            name="lane_camera",
            doc="Front camera -> classical lane-boundary detector -> regression to the offset.",
            factory="cegis.runtime.sim.perception.lane_camera:LaneCamera",
            unit="m",
            estimates="lane_offset",
            options=CAMERA_OPTIONS,
            data=("cegis.runtime.sim:weights/lane_camera.json",),
        ),
        PerceptionInfo(
            name="compass",
            doc="Exact heading relative to the road (compass and HD map).",
            factory="cegis.runtime.sim.perception.exact:Compass",
            unit="rad",
            estimates="heading",
        ),
        PerceptionInfo(
            name="speedometer",
            doc="Exact forward speed.",
            factory="cegis.runtime.sim.perception.exact:Speedometer",
            unit="m/s",
            estimates="speed",
        ),
        _cone_detector(
            "cone_detector",
            "ConeDetector",
            "Front camera -> small CNN cone detector -> distance from the box; inf when no "
            "cone is detected.",
        ),
        _cone_detector(
            "cone_detector_400",
            "ConeDetector400",
            "cone_detector's network trained on 400 frames instead of 2,000: it reads red "
            "and orange broken cars at about half their distance from 3 to 30 m.",
        ),
    ),
)
