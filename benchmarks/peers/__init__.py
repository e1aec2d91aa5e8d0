"""FORAGE-5 on VMAS and IR-SIM beside swarmforage: ``python -m benchmarks.peers``."""
