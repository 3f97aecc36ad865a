"""MuJoCo: the model builder, the actuator callback and its compiled twin, the simulator and
the benches; imports ``model``, ``physics`` and ``util``."""
