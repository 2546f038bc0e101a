"""demcal: calibrate DEM contact parameters with templated LIGGGHTS bench tests."""

__version__ = "0.1.0"
