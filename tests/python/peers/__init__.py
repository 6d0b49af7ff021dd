"""Peer masters for the project's SSP systems: a Python Jacobi loop over fmpy's FMU2Slave that
reproduces the Rust master's documented FMI call sequence (`jacobi`), an independent reader of
the system files (`system`), and runners for the Rust master, fmpy's simulate_ssp and Ecos
(`tools`). Used by test_cosim_peers.py and bench_peers.py."""

from .jacobi import JacobiMaster, Result, gauss_seidel_order
from .system import System, read_system

__all__ = ["JacobiMaster", "Result", "System", "gauss_seidel_order", "read_system"]
