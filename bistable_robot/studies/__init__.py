"""Many runs and what they make: the calibration fits, bench CSVs, the validation table,
cross-validation, intervals, sweeps and their figure, reports; imports ``sim`` and below, never
``show`` and never mujoco directly."""
