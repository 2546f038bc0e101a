"""Readers: the only code that touches engine output files."""

from orchestrator.io.dump import read_dump, read_dump_frames
from orchestrator.io.frame import ParticleFrame
from orchestrator.io.series import read_series
from orchestrator.io.vtk import read_vtk

__all__ = ["ParticleFrame", "read_dump", "read_dump_frames", "read_series", "read_vtk"]
