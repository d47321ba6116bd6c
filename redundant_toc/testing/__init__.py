"""Problem generators for checking the solver: seeded random problems solved by ours and by toppra
(:mod:`.random_cases`), and hypothesis strategies that fuzz the problem file and the pipeline
(:mod:`.fuzz`, needs hypothesis). The package's tests and benchmark scripts use them; nothing else
in the package imports them.
"""
