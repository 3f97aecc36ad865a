"""The robot as data (``RobotDesign`` and its TOML, the stored calibration record) and its
scenes and run settings; imports ``physics`` and ``util``, never mujoco."""
