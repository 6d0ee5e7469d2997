"""URDF + overlay -> ``CompiledVehicle`` (Pinocchio model, links, thrusters, allocation, models)."""
