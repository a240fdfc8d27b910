"""Identifying the planar PUMA from a log in the course simulator's format (``puma-identify``):
reading the log (``log``), replaying its joint law on a plant (``replay``), the least-squares fits of
the geometry, the log's law and the joints' inertia and friction (``fit``) and the bounded least
squares and correlation-robust standard errors they use (``lsq``)."""
