"""wmr-mj: a MuJoCo physics-based validation testbed for controllers of nonholonomic wheeled mobile robots."""

__version__ = "0.1.0"
