"""Force models, dynamics, the integrator, command sources and recorders."""
