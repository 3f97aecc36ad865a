"""Helpers every layer may use (input checks, atomic writes, errors, units, the disk cache, the
code digest, the GL backend choice); imports no other layer of the package."""
