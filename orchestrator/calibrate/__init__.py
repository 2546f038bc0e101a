"""Calibrators (ask/tell) and the objective, analysis and surfaces they share."""

from orchestrator.calibrate.base import Calibrator, Observation, Result
from orchestrator.calibrate.factorial import Factorial
from orchestrator.calibrate.gsmc import GSMC
from orchestrator.calibrate.gsmc_mf import MultiFidelityGSMC
from orchestrator.calibrate.space import Space
from orchestrator.workflow.targets import Target

__all__ = [
    "GSMC",
    "Calibrator",
    "Factorial",
    "MultiFidelityGSMC",
    "Observation",
    "Result",
    "Space",
    "Target",
]
