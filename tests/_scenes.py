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


#: A 2432 cantilever of 16 x 8 cells (CSR storage of the reduced tangent) under a tip force,
#: one load step: a scene for comparing the sparse backends.
QUAD_CANTILEVER = {
    "mesh": {"element": "2432", "rectangle": {"length": 0.5, "height": 0.05, "nx": 16,
                                              "ny": 8}},
    "material": {"E": 2.0e6, "nu": 0.3, "thickness": 0.01},
    "support": [{"on": "left", "fix": "clamp"}],
    "load": [{"at": [0.5, 0.0], "force": [0.0, -0.0125]}],
    "analysis": {"type": "static", "load_steps": 1, "tolerance": 1e-10},
    "probes": {"tip": [0.5, 0.025]}}
