"""urblc: the Underwater Rigid Body Library Compiler.

Data flow: ``urblc.schema`` (YAML overlay -> frozen spec) -> ``urblc.compile``
(URDF + spec -> CompiledVehicle with a Pinocchio model and its ``urblc.models``) ->
``urblc.runtime`` (command source -> simulator) -> ``urblc.record`` (CSV, plots).
See docs/architecture.md.
"""

__version__ = "0.1.0"
