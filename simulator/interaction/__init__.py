"""Train–bridge coupling: the assembled problem, its time-stepping kernels and the response."""

from simulator.interaction.solve import Coupling, CouplingNotConverged, Formulation, Response, SolverInput, solve

__all__ = ["Coupling", "CouplingNotConverged", "Formulation", "Response", "SolverInput", "solve"]
