"""Time-optimal redundancy resolution: search the resolution for the shortest minimum time.

The minimum time of a path is minimal only for the joint path that the redundancy resolution
picked. This package searches the resolution itself (:mod:`.spaces`: the start configuration on
its self-motion, a null-space motion along the path, the constants of the obstacle-avoiding
resolution) with a seeded gradient-free optimizer (:mod:`.optimize`), each candidate timed by our
phase-plane solver (:mod:`.evaluate`), in this process, a local process pool or on a Dask cluster
(:mod:`.executors`); :mod:`.report` verifies the winner and writes it out.
"""
