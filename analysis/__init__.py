"""The reproduction pipeline: one module per study, run by ``python -m analysis``."""
