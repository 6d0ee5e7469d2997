"""urblc's peers in the speed benchmark, on the shared problem (mujoco_peer, shared.yaml)."""
