"""Closed-loop simulation: scenario, the compiled and the reference engines, metrics."""

from assc_verify.simulation.result import DivergenceError, SimulationResult
from assc_verify.simulation.scenario import DISTURBANCES, Scenario

__all__ = ["DISTURBANCES", "DivergenceError", "Scenario", "SimulationResult"]
