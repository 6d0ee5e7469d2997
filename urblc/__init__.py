"""urblc: the Underwater Rigid Body Library Compiler.

Data flow: ``urblc.schema`` (YAML overlay -> frozen spec) -> ``urblc.compile``
(URDF + spec -> CompiledVehicle with a Pinocchio model and its ``urblc.models``) ->
``urblc.runtime`` (command source -> simulator) -> ``urblc.record`` (CSV, plots).
See docs/architecture.md.
"""

__version__ = "0.1.0"


def __getattr__(name: str):
    """``urblc.simulate_batch`` and ``urblc.sweep``, imported on first use.

    (So ``import urblc`` stays light.) ``urblc.simulate_batch`` is
    ``urblc.runtime.batch.simulate_batch``; ``urblc.sweep`` is the module ``urblc.sweep``,
    callable as ``urblc.sweep("sweep.yaml")`` (``run_sweep``).
    """
    import importlib

    if name == "simulate_batch":
        return importlib.import_module("urblc.runtime.batch").simulate_batch
    if name == "sweep":
        return importlib.import_module("urblc.sweep")
    raise AttributeError(f"module 'urblc' has no attribute {name!r}")
