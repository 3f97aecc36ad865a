"""The robot's physics in SI units, numpy and scipy only (elastomer, DEA, elastica links,
mechanism, Bi-DEA, frame, pads, drive, gait); imports only ``util``, never mujoco."""
