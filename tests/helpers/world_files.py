"""World files written for the importers to read: a small SemaFORR/Menge scene (laid out the way
GCWorld's file is) and ROS map_server maps (a PGM image with its YAML beside it)."""

from __future__ import annotations

import numpy as np
import yaml
from PIL import Image

PROFILES = """
    <AgentProfile name="group1">
        <Common max_angle_vel="360" r="0.1" class="1" start_angle="-1.91986" end_angle="1.9194"
                increment="0.005817" range_max="25"/>
    </AgentProfile>
    <AgentProfile name="group2" inherits="group1">
        <Common class="2" r="0.1"/>
    </AgentProfile>
"""

GROUPS = """
    <!--
    <AgentGroup>
        <ProfileSelector type="const" name="group1" />
        <Generator type="explicit"><Agent p_x="99" p_y="99"/></Generator>
    </AgentGroup>
    -->
    <AgentGroup>
        <ProfileSelector type="const" name="group2" />
        <StateSelector type="const" name="Walk1" />
        <Generator type="explicit" displace_dist="u" displace_min="0.0" displace_max="0.1">
            <Agent p_x="2" p_y="4"/>
            <Agent p_x="8" p_y="4"/>
        </Generator>
    </AgentGroup>
"""

# A 10 m x 8 m room (one closed ring of 4 vertices), an inner wall given as a closed
# two-vertex obstacle (GCWorld's style), an open L of 3 vertices, and a commented-out post.
OBSTACLES = """
<ObstacleSet type="explicit" class="1">
    <Obstacle closed="1">
        <Vertex p_x="0" p_y="0"/><Vertex p_x="10" p_y="0"/>
        <Vertex p_x="10" p_y="8"/><Vertex p_x="0" p_y="8"/>
    </Obstacle>
    <Obstacle closed="1">
        <Vertex p_x="5" p_y="0"/><Vertex p_x="5" p_y="3"/>
    </Obstacle>
    <!-- <Obstacle closed="1"><Vertex p_x="1" p_y="1"/><Vertex p_x="2" p_y="2"/></Obstacle> -->
    <Obstacle>
        <Vertex p_x="7" p_y="8"/><Vertex p_x="7" p_y="6"/><Vertex p_x="9" p_y="6"/>
    </Obstacle>
</ObstacleSet>
"""


def scene(profiles: str = PROFILES, groups: str = GROUPS, obstacles: str = OBSTACLES) -> str:
    return f'<?xml version="1.0"?>\n<Experiment version="2.0">\n{profiles}{groups}{obstacles}</Experiment>\n'


def write_scene(tmp_path, text: str | None = None, name: str = "tinyS.xml"):
    path = tmp_path / name
    path.write_text(scene() if text is None else text, encoding="utf-8")
    return path


FREE, OCC, UNKNOWN = 254, 0, 205  # the grey levels map_saver writes


def write_map(tmp_path, pixels, name: str = "map", image_file: str | None = None, **fields):
    """Write `pixels` (rows top to bottom, as in the image file) and a map YAML; returns its path."""
    img_name = image_file or f"{name}.pgm"
    Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(tmp_path / img_name)
    doc = {"image": img_name, "resolution": 1.0, "origin": [0.0, 0.0, 0.0], "negate": 0,
           "occupied_thresh": 0.65, "free_thresh": 0.196}
    doc.update(fields)
    doc = {k: v for k, v in doc.items() if v is not None}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path
