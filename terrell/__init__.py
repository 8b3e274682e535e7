"""terrell: what the world looks like near the speed of light.

Special-relativistic rendering by GPU rasterization with adaptive tessellation
(Yamashita, *Special Relativistic Computer Graphics for Fast Moving Viewpoint and Objects*).
Units: c = 1; 4-vectors are (t, x, y, z) with metric (+, -, -, -).
"""

__version__ = "0.1.0"
