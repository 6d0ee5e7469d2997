"""The thrusters' model: DC motor, propeller and ESC (paper section 2.3), or a thrust table.

Unlike the force models of the registry (``urblc.models``) it carries state of its own (per
thruster the rotor speed, the motor current and the lagged supply voltage), so ``System``
and the stepper lay out its rows; everything else of it lives here:

    schema.py    its keys in the overlay (``thrusters.<name>``: motor, propeller, rotor,
                 supply and ESC, or a table) and their checks
    params.py    the compile step (``thruster_params``: overlay -> ``ThrusterParams``
                 arrays, which the build artifact stores as thruster_<field>), the ESC map,
                 the tables and the steady bollard curves
    kernels.py   the runtime part: its arrays with the force geometry (``propeller``) and
                 the plain functions of them (thrust, load torque, ESC target, ...)
    summary.py   its lines in ``urblc build``
    fit.py       the T200 calibration against Blue Robotics' bollard data

The thrusters' layout (axes, rotor centres) and the allocation are the vehicle's
(``urblc.compile.vehicle``, ``urblc.compile.thrusters``).
"""
