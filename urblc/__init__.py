"""urblc: the Underwater Rigid Body Library Compiler.

Data flow: ``urblc.schema`` (YAML overlay -> frozen spec) -> ``urblc.compile``
(URDF + spec -> CompiledVehicle with a Pinocchio model) -> ``urblc.runtime``
(command source -> simulator -> recorder).
"""

__version__ = "0.1.0"
