"""Pictures of runs: videos, link drawings, the viewer, trajectory files and their plots;
imports ``sim`` and below, never ``studies``."""
