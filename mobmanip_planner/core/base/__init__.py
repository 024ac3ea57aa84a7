"""Lowest layer: generated C code (``codegen``), the one RK4 scheme (``integrator``), the config
folder (``paths``) and the root of the bad-input errors (``errors``). Imports nothing of the package."""
