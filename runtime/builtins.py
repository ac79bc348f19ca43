"""The worlds, agent kinds and perception modules that ship with cegis (metadata only)."""

from cegis.runtime.registry import AgentKindInfo, PerceptionInfo, Plugin, Quantity, WorldInfo

_POSE = (
    Quantity("lane_offset", "m", "signed distance of the car's center from its lane's center"),
    Quantity("heading", "rad", "yaw relative to the road direction (positive to the left)"),
    Quantity("speed", "m/s", "forward speed"),
)

CAR = AgentKindInfo(
    name="Car",
    doc="A full-size car driven through its steering and brakes; holds its initial speed "
    "unless the controller brakes.",
    properties=(*_POSE, Quantity("lane", "", "lane index, 0 is the rightmost")),
    observables=(*_POSE, Quantity("x", "m", "position along the road"), Quantity("y", "m")),
    actuators=(
        Quantity("steer", "rad", "front wheel angle, positive to the left"),
        Quantity("brake", "m/s^2", "commanded deceleration, >= 0"),
    ),
)

BLOCKADE = AgentKindInfo(
    name="Blockade",
    doc="Construction cones across two lanes with a broken-down car behind them.",
    properties=(
        Quantity("car_hue", "", "hue of the broken car in [0, 1] (cones are orange, about 0.07)"),
        Quantity("car_yaw", "rad", "yaw of the broken car"),
    ),
    observables=(Quantity("distance", "m", "from the ego's front bumper to the cone line"),),
    actuators=(),
)

FOLLOWER = AgentKindInfo(
    name="Follower",
    doc="A car behind the ego at the same speed that knows where the cones are and brakes "
    "optimally for them (it does not react to the ego).",
    properties=(Quantity("speed", "m/s", "initial speed"),),
    observables=(
        Quantity("gap", "m", "from the follower's front bumper to the ego's rear bumper"),
        Quantity("speed", "m/s"),
    ),
    actuators=(),
)

BUILTINS = Plugin(
    worlds=(
        WorldInfo(
            name="pybullet.straight_road",
            doc="A long straight multi-lane road with painted lane markings.",
            factory="cegis.runtime.sim.worlds:StraightRoad",
            properties=(
                Quantity("lanes", "", "number of lanes"),
                Quantity("lane_width", "m"),
                Quantity("light", "", "light intensity factor"),
            ),
            agent_kinds=("Car",),
            observables=(Quantity("road.heading", "rad", "direction of the road"),),
        ),
        WorldInfo(
            name="pybullet.cone_blockade",
            doc="A road blocked by cones and a broken-down car; traffic in the free lane; a "
            "follower behind the ego.",
            factory="cegis.runtime.sim.worlds:ConeBlockade",
            properties=(
                Quantity("traffic_speed", "m/s", "speed of the cars in the free lane"),
                Quantity("lanes", "", "number of lanes"),
            ),
            agent_kinds=("Car", "Blockade", "Follower"),
        ),
    ),
    agent_kinds=(CAR, BLOCKADE, FOLLOWER),
    perception=(
        PerceptionInfo(
            name="lane_camera",
            doc="Front camera -> classical lane-boundary detector -> regression to the offset.",
            factory="cegis.runtime.sim.perception.lane_camera:LaneCamera",
            unit="m",
            estimates="lane_offset",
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
        PerceptionInfo(
            name="cone_detector",
            doc="Front camera -> small CNN cone detector -> distance from the box; inf when no "
            "cone is detected.",
            factory="cegis.runtime.sim.perception.cone_detector:ConeDetector",
            unit="m",
            estimates="blockade.distance",
        ),
    ),
)
