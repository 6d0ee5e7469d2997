"""What advances the state: dynamics, the integrator, the run loop, command sources."""
