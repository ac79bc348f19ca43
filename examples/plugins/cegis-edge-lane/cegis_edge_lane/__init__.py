"""An example cegis plugin: `edge_lane_camera`, a lane-offset detector that needs no
calibration. It finds the lane's boundaries as the strongest brightness edges in one band of
image rows and converts their image positions to metres through the camera's geometry.

Installing this package (pip install examples/plugins/cegis-edge-lane) adds the name to every
.scn file: `perception edge_lane_camera -> d_hat`.
"""

from cegis.runtime.builtins import CAMERA_OPTIONS
from cegis.runtime.plugin import PerceptionInfo, Plugin, Quantity

# The one declaration of the option: lint checks scenarios against it, the detector reads it.
LOOK_AHEAD = Quantity(
    "look_ahead", "m", "distance of the row band used", default=6.0, low=2.0, high=40.0
)

PLUGIN = Plugin(
    perception=(
        PerceptionInfo(
            name="edge_lane_camera",
            doc="Front camera -> gradient edges in one row band -> offset from the lane centre.",
            factory="cegis_edge_lane.detector:EdgeLaneCamera",
            unit="m",
            estimates="lane_offset",
            worlds=("pybullet.straight_road",),
            options=(*CAMERA_OPTIONS, LOOK_AHEAD),
        ),
    )
)
