"""Scene texts shared by several test modules."""

#: A 1222 cantilever of four elements under a tip force (5 load steps).
BEAM_SCENE = """\
[mesh]
element = "1222"
line = { length = 0.5, n = 4, height = 0.05 }

[material]
E = 2.0e6
nu = 0.3
thickness = 0.01

[[support]]
on = "left"
fix = "clamp"

[[load]]
at = [0.5, 0.0]
force = [0.0, -0.8]

[analysis]
load_steps = 5
"""
