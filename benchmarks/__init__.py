"""swarmforage benchmarks: they print numbers; tests assert behaviour."""
