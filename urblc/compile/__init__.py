"""URDF + overlay -> ``CompiledVehicle`` (Pinocchio model, field terms, thrusters, allocation)."""
