"""Development harnesses shared by the tests and the benchmarks (not part of the product).

``server_process.ServerProcess`` runs a real ``grasper serve`` on a free loopback port.
Tests and ``bench/`` both import from here; neither imports the other.
"""
